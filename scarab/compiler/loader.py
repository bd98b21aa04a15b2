"""Pass 1: read a YAML file, keeping the line and column of every node.

The result is plain data (dicts, lists, scalars) plus a table from each value's path
(``("signals", "leg", "step")``) to the span of its YAML node, and for string scalars
the information needed to map a column inside the string back to the file.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import yaml

from .diagnostics import Diagnostic, SourceCache, Span, SpecError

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


def load_yaml(path: str, text: str, sources: SourceCache) -> Document:
    """Parse ``text`` (the contents of ``path``) into a Document, or raise SpecError."""
    sources.add(path, text)
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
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
    lines = text.splitlines()
    if root is None:
        doc.data = {}
        doc.spans[()] = Span(path, 1, 1)
        return doc
    doc.data = _convert(root, (), doc, lines, sources)
    return doc


def _convert(node: yaml.Node, at: Path, doc: Document, lines: list[str], sources: SourceCache) -> Any:
    doc.spans[at] = _span(doc.path, node)
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise SpecError(Diagnostic("error", "mapping keys must be plain names", _span(doc.path, key_node)), sources)
            key = yaml.SafeLoader.construct_scalar(yaml.SafeLoader(""), key_node)
            if key in out:
                raise SpecError(
                    Diagnostic("error", f"duplicate key '{key}'", _span(doc.path, key_node),
                               hint="each name may be defined once"), sources)
            doc.spans[at + (key, "<key>")] = _span(doc.path, key_node)
            out[key] = _convert(value_node, at + (key,), doc, lines, sources)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_convert(item, at + (i,), doc, lines, sources) for i, item in enumerate(node.value)]
    # scalar: resolve the type the way SafeLoader would (ints, floats, bools, null, strings)
    loader = yaml.SafeLoader("")
    value = loader.construct_object(node, deep=True)
    style = node.style
    s = node.start_mark
    if style in ("|", ">"):
        body_line = s.line + 2
        indent = 0
        for ln in lines[s.line + 1:]:
            if ln.strip():
                indent = len(ln) - len(ln.lstrip(" "))
                break
        doc.scalars[at] = ScalarPos(doc.spans[at], style, body_line, 1, indent)
    else:
        quote = 1 if style in ("'", '"') else 0
        doc.scalars[at] = ScalarPos(doc.spans[at], style, s.line + 1, s.column + 1 + quote, 0)
    return value
