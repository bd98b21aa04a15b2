"""Pass 1: read a YAML file, keeping the line and column of every node.

The result is plain data (dicts, lists, scalars) plus a table from each value's path
(``("signals", "leg", "step")``) to the span of its YAML node, and for string scalars
the information needed to map a column inside the string back to the file.

What YAML offers beyond plain data is refused where it is written: tags (``!foo``),
an alias inside the node it names, and characters YAML cannot read.  The limits of
``scarab.limits`` (size, nesting, nodes with aliases expanded) are checked as the
file is read, so a file past one costs no more than reading up to it.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import yaml

from .. import limits
from ..files import LINE_BREAK, FileError, decode, open_regular, position
from .diagnostics import UNPRINTABLE, Diagnostic, SourceCache, Span, SpecError

Path = tuple[Any, ...]


@dataclass(frozen=True)
class ScalarPos:
    """Where a scalar's text starts, and how its lines map to file lines."""

    span: Span
    style: str | None  # None (plain), "'", '"', "|", ">"
    body_line: int  # file line of the first character of the value's text
    body_col: int  # file column of that character
    indent: int  # for block scalars: the content's indentation (columns)

    def at(self, line: int, col: int) -> tuple[int, int]:
        """File (line, col) of the character at (line, col) of the scalar's value (1-based)."""
        if self.style in ("|", ">"):
            return self.body_line + line - 1, self.indent + col
        if line == 1:
            return self.body_line, self.body_col + col - 1
        return self.body_line + line - 1, col  # folded plain/quoted lines: best effort


@dataclass
class Document:
    path: str
    data: Any
    spans: dict[Path, Span]
    scalars: dict[Path, ScalarPos]

    def span(self, path: Path) -> Span | None:
        """The span of ``path`` or of its nearest ancestor that has one."""
        path = tuple(path)
        while path:
            if path in self.spans:
                return self.spans[path]
            path = path[:-1]
        return self.spans.get(())


def _span(path: str, node: yaml.Node) -> Span:
    s, e = node.start_mark, node.end_mark
    return Span(path, s.line + 1, s.column + 1, e.line + 1, e.column + 1)


def _mark_span(path: str, mark) -> Span:
    return Span(path, mark.line + 1, mark.column + 1)


def _fail(message: str, span: Span, sources: SourceCache, hint: str | None = None) -> SpecError:
    return SpecError(Diagnostic("error", message, span, hint), sources)


def read_spec(path: str, budget: int, sources: SourceCache) -> str:
    """The text of the spec (or module) at ``path``, which may have up to ``budget`` bytes.

    Raises:
        SpecError: the file cannot be read, is not a regular file, is larger than the
            budget (located at the first byte past it) or is not UTF-8 (at the bad byte).
    """
    try:
        with open_regular(path, None, "spec") as fh:
            data = fh.read(budget + 1)
        if len(data) > budget:
            text = data[:budget].decode("utf-8", errors="replace")
            sources.add(path, text)
            line, col = position(text, len(text))
            raise _fail(f"a spec and its modules may have at most {limits.SPEC_BYTES:,} bytes together",
                        Span(path, line, col), sources, "docs/limits.md lists Scarab's limits")
        return decode(data)
    except FileError as exc:
        if exc.line is None:
            raise SpecError(Diagnostic("error", exc.message, None, exc.hint or "check the path")) from None
        sources.add(path, data.decode("utf-8", errors="replace"))
        raise _fail(exc.message, Span(path, exc.line, exc.col), sources, exc.hint) from None


_NAMES = {0: "NUL", 7: "bell", 8: "backspace", 0x0B: "vertical tab", 0x0C: "form feed",
          0x1B: "escape", 0x7F: "delete", 0xFFFE: "a noncharacter", 0xFFFF: "a noncharacter"}


def _check_characters(path: str, text: str, sources: SourceCache) -> None:
    """Refuse the characters YAML refuses, naming the first and where it is."""
    m = UNPRINTABLE.search(text)
    if m is not None:
        code = ord(m.group())
        name = _NAMES.get(code, "a control character")
        line, col = position(text, m.start())
        raise _fail(f"character U+{code:04X} ({name}) cannot be in a spec", Span(path, line, col), sources,
                    "remove it; inside a string, write it as an escape such as \\n or \\t")


_TEXT = {"tag:yaml.org,2002:timestamp", "tag:yaml.org,2002:value", "tag:yaml.org,2002:merge"}


class _Resolver(yaml.resolver.Resolver):
    """YAML 1.1's implicit types but dates, ``=`` and ``<<``: Scarab has no dates, and the
    other two are not values, so ``2024-01-02``, ``=`` and ``<<`` stay text."""

    yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag not in _TEXT]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}


_Parser = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser when there is one: 10x faster


def _compose(text: str, path: str, sources: SourceCache) -> yaml.Node | None:
    """The one document of ``text`` as YAML nodes, built from the parser's events.

    The spec's rules are checked as the events come: no tags, no alias inside the node
    it names, nesting within ``limits.YAML_DEPTH``; PyYAML's composer would recurse
    once per level and follow nothing of them.
    """
    resolver = _Resolver()
    anchors: dict[str, yaml.Node] = {}
    open_anchors: set[str] = set()
    stack: list[list] = []  # the collections being built: [node, its anchor, a mapping's key waiting for its value]
    root: yaml.Node | None = None
    documents = 0

    def fail(message: str, mark, hint: str) -> SpecError:
        return _fail(message, _mark_span(path, mark), sources, hint)

    def add(node: yaml.Node) -> None:
        nonlocal root
        if not stack:
            root = node
            return
        top = stack[-1]
        if isinstance(top[0], yaml.SequenceNode):
            top[0].value.append(node)
        elif top[2] is None:
            top[2] = node
        else:
            top[0].value.append((top[2], node))
            top[2] = None

    for event in yaml.parse(text, Loader=_Parser):
        if isinstance(event, yaml.DocumentStartEvent):
            documents += 1
            if documents > 1:
                raise fail("a spec is one YAML document", event.start_mark, "remove the '---' that starts another")
            continue
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in open_anchors:
                raise fail(f"the alias *{event.anchor} is inside the node it names", event.start_mark,
                           "a value cannot contain itself")
            if event.anchor not in anchors:
                raise fail(f"the alias *{event.anchor} names no anchor", event.start_mark,
                           f"write &{event.anchor} before the value it names")
            add(anchors[event.anchor])
            continue
        if isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            node, anchor, _ = stack.pop()
            open_anchors.discard(anchor)
            node.end_mark = event.end_mark
            add(node)
            continue
        if not isinstance(event, yaml.NodeEvent):
            continue  # stream and document ends
        tag = event.tag
        if tag not in (None, "!"):
            tag = tag.replace("tag:yaml.org,2002:", "!!", 1)
            raise fail(f"YAML tag '{tag}' has no meaning in a spec", event.start_mark,
                       "remove the tag; quote a value to make it text")
        if event.anchor is not None and event.anchor in anchors:
            raise fail(f"the anchor &{event.anchor} is defined twice", event.start_mark, "give each anchor its own name")
        if isinstance(event, yaml.ScalarEvent):
            node = yaml.ScalarNode(resolver.resolve(yaml.ScalarNode, event.value, event.implicit), event.value,
                                   event.start_mark, event.end_mark, event.style)
            if event.anchor is not None:
                anchors[event.anchor] = node
            add(node)
            continue
        if len(stack) >= limits.YAML_DEPTH:
            raise fail(f"mappings and lists nest more than {limits.YAML_DEPTH} levels deep here", event.start_mark,
                       "a spec this deep is not meant to be written; split it into signals")
        if isinstance(event, yaml.SequenceStartEvent):
            node = yaml.SequenceNode("tag:yaml.org,2002:seq", [], event.start_mark, None, event.flow_style)
        else:
            node = yaml.MappingNode("tag:yaml.org,2002:map", [], event.start_mark, None, event.flow_style)
        if event.anchor is not None:
            anchors[event.anchor] = node
            open_anchors.add(event.anchor)
        stack.append([node, event.anchor, None])
    return root


def load_yaml(path: str, text: str, sources: SourceCache) -> Document:
    """Parse ``text`` (the contents of ``path``) into a Document, or raise SpecError."""
    sources.add(path, text)
    _check_characters(path, text, sources)
    try:
        root = _compose(text, path, sources)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        span = Span(path, mark.line + 1, mark.column + 1) if mark else Span(path, 1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        raise SpecError(
            Diagnostic("error", f"invalid YAML: {problem}", span,
                       hint="check the indentation and quoting; expressions containing ': ' or starting with '{' need quotes"),
            sources,
        ) from None
    doc = Document(path, None, {}, {})
    if root is None:
        doc.data = {}
        doc.spans[()] = Span(path, 1, 1)
        return doc
    doc.data = _Converter(doc, LINE_BREAK.split(text), sources).convert(root, ())
    return doc


_INT = re.compile(r"[-+]?[0-9_]+")


class _Converter:
    """YAML nodes to plain data, counting nodes as aliases expand them (``limits.YAML_NODES``)."""

    def __init__(self, doc: Document, lines: list[str], sources: SourceCache) -> None:
        self.doc, self.lines, self.sources = doc, lines, sources
        self.constructor = yaml.constructor.SafeConstructor()
        self.nodes = 0

    def convert(self, node: yaml.Node, at: Path) -> Any:
        doc = self.doc
        self.nodes += 1
        if self.nodes > limits.YAML_NODES:
            raise _fail(f"this spec has more than {limits.YAML_NODES:,} YAML nodes (aliases count their whole value)",
                        _span(doc.path, node), self.sources, "use params and functions to share values")
        doc.spans[at] = _span(doc.path, node)
        if isinstance(node, yaml.MappingNode):
            out: dict[Any, Any] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    raise _fail("mapping keys must be plain names", _span(doc.path, key_node), self.sources)
                key = key_node.value
                if key in out:
                    raise _fail(f"duplicate key '{key}'", _span(doc.path, key_node), self.sources,
                                "each name may be defined once")
                doc.spans[at + (key, "<key>")] = _span(doc.path, key_node)
                out[key] = self.convert(value_node, at + (key,))
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.convert(item, at + (i,)) for i, item in enumerate(node.value)]
        return self.scalar(node, at)

    def scalar(self, node: yaml.ScalarNode, at: Path) -> Any:
        """A scalar as SafeLoader reads it (ints, floats, bools, null, strings), and its position."""
        doc = self.doc
        text = node.value
        if node.tag == "tag:yaml.org,2002:int" and _INT.fullmatch(text) and len(text) > limits.INT_DIGITS:
            value: Any = text  # the expression parser says it is too long, like for any Int literal
        else:
            try:
                value = self.constructor.construct_object(node, deep=True)
            except (ValueError, OverflowError):  # a number too long for Python to read (1:2:<5,000 digits>)
                value = text
        style = node.style
        s = node.start_mark
        if style in ("|", ">"):
            body_line = s.line + 2
            indent = 0
            for ln in self.lines[s.line + 1:]:
                if ln.strip():
                    indent = len(ln) - len(ln.lstrip(" "))
                    break
            doc.scalars[at] = ScalarPos(doc.spans[at], style, body_line, 1, indent)
        else:
            quote = 1 if style in ("'", '"') else 0
            doc.scalars[at] = ScalarPos(doc.spans[at], style, s.line + 1, s.column + 1 + quote, 0)
        return value
