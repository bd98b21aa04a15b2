"""Pass 3: turn one validated spec file into definitions with parsed expressions.

Every expression is parsed here, and every AST node's position is moved from the
expression's own text to the spec file, so later passes can point at the exact
character.  Nothing is resolved yet: names are still text.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError

from .. import limits
from ..dsl import ast as A
from ..dsl.parser import ParseError, parse_expr
from ..forms import EXPRESSION, OUTPUT, WRITTEN
from ..forms.base import Duration
from ..runtime.typecheck import short
from .diagnostics import Diagnostic, SourceCache, Span, SpecError, did_you_mean
from .loader import Document, Path
from .schema import FORMS, InputDecl, SpecModel, UseEntry, parse_duration


@dataclass
class PendingDuration:
    """A duration written as an expression of params (``every: update_interval``): its
    seconds are worked out once names are resolved (resolve.py), then replace it in
    ``opts``."""

    node: A.Node
    field: Duration
    span: Span
    text: str


@dataclass
class SignalDef:
    """One entry of ``signals:`` or ``outputs:`` (outputs are lifts)."""

    name: str
    kind: str  # a key of scarab.forms.FORMS
    exprs: dict[str, A.Node]  # role -> expression: expr, init, step, when, sample, value0, until0...
    refs: dict[str, list[tuple[str, Span]]]  # "over" -> the signal names the form is over
    opts: dict[str, Any]  # options written into the plan (durations, limits, stage count)
    span: Span
    doc: str | None = None
    meta: dict[str, Any] = field(default_factory=dict)  # compile-time notes, not in the plan (stage spans)


@dataclass
class InputDef:
    name: str
    type_text: str
    type_span: Span
    init: A.Node | None
    span: Span
    doc: str | None = None


@dataclass
class UseDef:
    module: str
    alias: str | None
    params: dict[str, A.Node]
    span: Span
    robot: str | None = None
    inputs: dict[str, A.Node] = field(default_factory=dict)  # the module's inputs, bound to this spec's expressions


@dataclass
class ModuleDef:
    """Everything one spec file declares, parsed but not resolved."""

    path: str
    name: str
    description: str | None
    uses: list[UseDef] = field(default_factory=list)
    robots: dict[str, str | None] | None = None
    robots_span: Span | None = None
    params: dict[str, tuple[A.Node, Span]] = field(default_factory=dict)
    inputs: dict[str, InputDef] = field(default_factory=dict)
    functions: dict[str, tuple[A.Node, Span]] = field(default_factory=dict)
    signals: dict[str, SignalDef] = field(default_factory=dict)
    outputs: dict[str, SignalDef] = field(default_factory=dict)
    tokens: int = 0  # how many tokens its expressions have (limits.TOKENS)


#: a duration that is not a literal is an expression when it names something (not 100 msec)
_NAMES_A_PARAM = re.compile(r"^\s*[A-Za-z_(]|[-+*/(]\s*[A-Za-z_]")
_PLAIN = 10 ** 18  # an Int of fewer digits goes through literal(), a longer one through the parser (its limit)
#: what the expression grammar reads as one token, near enough to count them
_TOKEN = re.compile(r'[A-Za-z0-9_.]+|"(?:[^"\\\n]|\\.)*"|\S')


_FIELD_NAME = re.compile(r"[a-z_][A-Za-z0-9_]*")


def _relocate(node: A.Node, doc: Document, at: Path) -> A.Node:
    pos = doc.scalars.get(at)
    for n in A.walk(node):
        n.file = doc.path
        if pos is not None:
            n.line, n.col = pos.at(n.line, n.col)
            n.end_line, n.end_col = pos.at(n.end_line, n.end_col)
        for p in _patterns(n):
            p.file = doc.path
            if pos is not None:
                p.line, p.col = pos.at(p.line, p.col)
                p.end_line, p.end_col = pos.at(p.end_line, p.end_col)
    return node


def _patterns(n: A.Node):
    pats: list = []
    if isinstance(n, A.Lambda):
        pats = list(n.params)
    elif isinstance(n, A.Let):
        pats = [p for p, _ in n.bindings]
    out = []
    while pats:
        p = pats.pop()
        out.append(p)
        if isinstance(p, A.PTuple):
            pats.extend(p.items)
    return out


class Frontend:
    """Builds a ModuleDef from a Document, collecting every diagnostic it can."""

    def __init__(self, doc: Document, sources: SourceCache, tokens: int = limits.TOKENS):
        self.doc, self.sources = doc, sources
        self.errors: list[Diagnostic] = []
        self.tokens_left = tokens  # of limits.TOKENS, what the spec's other files left
        self.tokens = 0

    def error(self, message: str, at: Path | Span | None, hint: str | None = None) -> None:
        span = at if isinstance(at, Span) or at is None else self.doc.span(at)
        self.errors.append(Diagnostic("error", message, span, hint))

    # ---- expressions ------------------------------------------------------
    def expr(self, value: Any, at: Path, depth: int = 0) -> A.Node | None:
        """Parse the YAML value at ``at`` as an expression (mappings are records).

        ``depth`` is how many YAML mappings and lists around it are part of the
        expression: they count towards ``limits.EXPR_DEPTH``.
        """
        span = self.doc.span(at)
        if value is None:
            self.error("missing expression", at, "write a value or an expression after the colon")
            return None
        if isinstance(value, (dict, list)) and depth >= limits.EXPR_DEPTH:
            self.error(f"this expression nests more than {limits.EXPR_DEPTH} levels deep", at,
                       "name parts of it as signals or params")
            return None
        if isinstance(value, dict):
            fields = []
            for k, v in value.items():
                if not _FIELD_NAME.fullmatch(str(k)):
                    self.error(f"{short(k)} is not a field name", self.doc.spans.get(at + (k, "<key>")) or span,
                               "field names start with a lower-case letter, then letters, digits and _")
                    return None
                sub = self.expr(v, at + (k,), depth + 1)
                if sub is None:
                    return None
                fields.append((str(k), sub))
            node = A.Record(fields)
        elif isinstance(value, list):
            items = []
            for i, v in enumerate(value):
                sub = self.expr(v, at + (i,), depth + 1)
                if sub is None:
                    return None
                items.append(sub)
            node = A.ListExpr(items)
        else:
            if isinstance(value, float) and not math.isfinite(value):
                self.error("a Float in a spec must be a finite number, at most about 1.8e308", at,
                           "infinity and NaN can be computed (exp(1000.0)), not written")
                return None
            if isinstance(value, (bool, float)) or isinstance(value, int) and -_PLAIN < value < _PLAIN:
                return self.literal(value, at)  # what parsing its text would give, without the parser
            text = str(value)
            self.count_tokens(text, at)
            try:
                return _relocate(parse_expr(text, limits.EXPR_DEPTH - depth), self.doc, at)
            except ParseError as exc:
                pos = self.doc.scalars.get(at)
                line, col = pos.at(exc.line, exc.col) if pos else (span.line, span.col)
                self.error(("syntax error: " if exc.syntax else "") + exc.message, Span(self.doc.path, line, col),
                           exc.hint)
                return None
        node.file = self.doc.path
        node.line, node.col, node.end_line, node.end_col = span.line, span.col, span.end_line or span.line, span.end_col or span.col
        return node

    def literal(self, value: bool | int | float, at: Path) -> A.Node:
        """A number or a bool YAML read, as the AST its text parses to (``-2`` is a minus of ``2``)."""
        pos = self.doc.scalars.get(at)
        span = self.doc.span(at)
        here = (lambda c: pos.at(1, c)) if pos is not None else (lambda c: (span.line, span.col + c - 1))
        text = repr(value)
        node: A.Node = A.Lit(abs(value) if text.startswith("-") else value)
        node.line, node.col = here(2 if text.startswith("-") else 1)
        node.end_line, node.end_col = here(len(text) + 1)
        if text.startswith("-"):
            node = A.UnOp("-", node)
            node.line, node.col = here(1)
            node.end_line, node.end_col = here(len(text) + 1)
        for n in A.walk(node):
            n.file = self.doc.path
        self.count_tokens(text, at)
        return node

    def count_tokens(self, text: str, at: Path) -> None:
        """Count an expression's tokens; past ``limits.TOKENS`` for the spec, stop reading it."""
        n = len(_TOKEN.findall(text))
        self.tokens += n
        self.tokens_left -= n
        if self.tokens_left < 0:
            self.error(f"a spec and its modules may have at most {limits.TOKENS:,} tokens in their expressions",
                       at, "docs/limits.md lists Scarab's limits")
            raise SpecError(self.errors, self.sources)

    def ref(self, value: Any, at: Path) -> tuple[str, Span] | None:
        """A signal name written where a form expects one."""
        span = self.doc.span(at)
        if isinstance(value, str) and value.replace(".", "_").isidentifier() and value[:1].islower():
            pos = self.doc.scalars.get(at)
            if pos is not None:
                line, col = pos.at(1, 1)
                span = Span(self.doc.path, line, col, line, col + len(value))
            return value, span
        self.error(f"expected the name of a signal, found {short(value)}", at,
                   "define the expression as a signal of its own and name it here")
        return None

    def refs(self, value: Any, at: Path) -> list[tuple[str, Span]]:
        if isinstance(value, list):
            out = [self.ref(v, at + (i,)) for i, v in enumerate(value)]
        else:
            out = [self.ref(value, at)]
        return [r for r in out if r is not None]

    # ---- validation -------------------------------------------------------
    def validate(self, model_cls, data: Any, at: Path):
        try:
            return model_cls.model_validate(data)
        except ValidationError as exc:
            seen = set()
            for err in exc.errors():
                loc = self._loc(err)
                if loc in seen:  # a union reports one error per member: say it once
                    continue
                seen.add(loc)
                self._schema_error(err, at, model_cls)
            return None

    @staticmethod
    def _loc(err: dict) -> tuple:
        return tuple(x for x in err["loc"] if not (isinstance(x, str) and ("[" in x or x in ("str", "int", "float", "bool", "dict", "list"))))

    def _value_at(self, path: Path):
        v = self.doc.data
        for p in path:
            try:
                v = v[p]
            except (KeyError, IndexError, TypeError):
                return ...
        return v

    def _schema_error(self, err: dict, at: Path, model_cls) -> None:
        loc = self._loc(err)
        path = at + loc
        kind = err["type"]
        field_name = loc[-1] if loc else None
        if kind != "missing" and loc and self._value_at(path) is None:
            key_span = self.doc.spans.get(path + ("<key>",)) or self.doc.span(path)
            self.error(f"'{field_name}' has no value", key_span,
                       "in {a: b, c: d} flow style, commas split entries: quote expressions that contain commas")
        elif kind == "extra_forbidden":
            allowed = sorted(getattr(model_cls, "model_fields", {}).keys()) if len(loc) == 1 else []
            allowed = [("as" if a == "as_" else a) for a in allowed]
            hint = did_you_mean(str(field_name), allowed) if allowed else None
            if hint is None and allowed:
                hint = "allowed here: " + ", ".join(allowed)
            key_span = self.doc.spans.get(path + ("<key>",)) or self.doc.span(path)
            self.error(f"unknown field '{field_name}'", key_span, hint)
        elif kind == "missing":
            self.error(f"missing field '{field_name}'", path[:-1], f"add '{field_name}: ...'")
        else:
            msg = err["msg"]
            if msg.startswith("Value error, "):
                msg = msg[len("Value error, "):]
            where = f"'{field_name}': " if isinstance(field_name, str) else ""
            self.error(f"{where}{msg[0].lower() + msg[1:]}", path)

    # ---- the module -------------------------------------------------------
    def build(self) -> ModuleDef:
        data = self.doc.data
        if not isinstance(data, dict):
            self.error("a spec must be a mapping with at least 'name:'", ())
            raise SpecError(self.errors, self.sources)
        spec = self.validate(SpecModel, data, ())
        if spec is None:
            raise SpecError(self.errors, self.sources)
        self._count(spec)
        mod = ModuleDef(self.doc.path, spec.name, spec.description)
        self._uses(spec, mod)
        self._robots(spec, mod)
        for name, value in spec.params.items():
            node = self.expr(value, ("params", name))
            if node is not None:
                mod.params[name] = (node, self._key(("params", name)))
        for name, value in spec.inputs.items():
            self._input(name, value, mod)
        for name, value in spec.functions.items():
            node = self.expr(value, ("functions", name))
            if node is None:
                continue
            if not isinstance(node, A.Lambda):
                self.error(f"function '{name}' must be a lambda", ("functions", name),
                           "write it as \\x, y -> expression")
                continue
            mod.functions[name] = (node, self._key(("functions", name)))
        for name, value in spec.signals.items():
            sig = self._signal(name, value)
            if sig is not None:
                mod.signals[name] = sig
        for name, value in spec.outputs.items():
            node = self.expr(value, ("outputs", name))
            if node is not None:
                mod.outputs[name] = SignalDef(name, OUTPUT.kind, {"expr": node}, {}, {}, self._key(("outputs", name)))
        if self.errors:
            raise SpecError(self.errors, self.sources)
        return mod

    def _count(self, spec: SpecModel) -> None:
        """Refuse a file defining more than ``limits.DEFINITIONS`` names before parsing any of them."""
        n = 0
        for part in ("params", "inputs", "functions", "signals", "outputs"):
            for name in getattr(spec, part):
                n += 1
                if n > limits.DEFINITIONS:
                    self.error(f"a spec and its modules may define at most {limits.DEFINITIONS:,} signals, inputs, "
                               "outputs, params and functions (each use of a module counts one more)",
                               self._key((part, name)), "docs/limits.md lists Scarab's limits")
                    raise SpecError(self.errors, self.sources)

    def _key(self, at: Path) -> Span:
        return self.doc.spans.get(at + ("<key>",)) or self.doc.span(at)

    def _uses(self, spec: SpecModel, mod: ModuleDef) -> None:
        for i, entry in enumerate(spec.use):
            at = ("use", i)
            if isinstance(entry, str):
                mod.uses.append(UseDef(entry, None, {}, self.doc.span(at)))
                continue
            params, inputs = {}, {}
            for k, v in entry.params.items():
                node = self.expr(v, at + ("params", k))
                if node is not None:
                    params[k] = node
            for k, v in entry.inputs.items():
                node = self.expr(v, at + ("inputs", k))
                if node is not None:
                    inputs[k] = node
            mod.uses.append(UseDef(entry.module, entry.as_, params, self.doc.span(at), entry.robot, inputs))

    def _robots(self, spec: SpecModel, mod: ModuleDef) -> None:
        if spec.robots is None:
            return
        mod.robots_span = self.doc.span(("robots",))
        if isinstance(spec.robots, list):
            names = {r: None for r in spec.robots}
        else:
            names = {r: (d.profile if d else None) for r, d in spec.robots.items()}
        for r in names:
            if not r.isidentifier() or not r[:1].islower():
                self.error(f"'{r}' is not a valid robot name", ("robots",), "robot names start with a lower-case letter")
        if not names:
            self.error("'robots' is empty", ("robots",), "name at least one robot, or remove 'robots:' for one unnamed robot")
        mod.robots = names

    def _input(self, name: str, value: Any, mod: ModuleDef) -> None:
        at = ("inputs", name)
        if isinstance(value, str):
            decl = InputDecl(type=value)
            type_at = at
        else:
            decl = value
            type_at = at + ("type",)
        init = self.expr(decl.init, at + ("init",)) if decl.init is not None else None
        pos = self.doc.scalars.get(type_at)
        tspan = self.doc.span(type_at)
        if pos is not None:
            line, col = pos.at(1, 1)
            tspan = Span(self.doc.path, line, col, line, col + len(decl.type))
        mod.inputs[name] = InputDef(name, decl.type, tspan, init, self._key(at), decl.doc)

    def _signal(self, name: str, value: Any) -> SignalDef | None:
        at = ("signals", name)
        key = self._key(at)
        if not isinstance(value, dict):
            node = self.expr(value, at)
            return SignalDef(name, EXPRESSION.kind, {"expr": node}, {}, {}, key) if node is not None else None
        forms = [k for k in value if k in FORMS]
        if len(forms) != 1:
            if forms:
                self.error(f"signal '{name}' has more than one form: {', '.join(forms)}", at,
                           "split it into one signal per form")
            else:
                guess = next((did_you_mean(str(k), FORMS) for k in value if did_you_mean(str(k), FORMS)), None)
                self.error(f"signal '{name}' is a mapping but names no form", at,
                           guess or "use an expression, or one of: " + ", ".join(sorted(FORMS))
                           + "; to write a record, quote it: \"{x: 1}\"")
            return None
        kind = forms[0]
        model = self.validate(FORMS[kind], value, at)
        if model is None:
            return None
        exprs, refs, opts, meta = WRITTEN[kind].parse(self, value, model, at)
        return SignalDef(name, kind, exprs, refs, opts, key, model.doc, meta)

    # ---- what the forms' parse hooks use ------------------------------------
    def span(self, at: Path) -> Span:
        return self.doc.span(at)

    def field_expr(self, value: dict, field_name: str, at: Path) -> A.Node | None:
        """The expression of an optional or required field of a form, None when absent or wrong."""
        v = value.get(field_name)
        return self.expr(v, at + (field_name,)) if v is not None else None

    def duration(self, value: dict, f: Duration, at: Path) -> float | PendingDuration | None:
        """Seconds for a duration field, or an expression of params to work them out from
        later; None (and an error) when it is neither, or not a positive duration in its bounds."""
        written = value[f.name]
        seconds = parse_duration(written)
        if seconds is None and isinstance(written, str) and _NAMES_A_PARAM.search(written):
            try:
                parse_expr(written)
            except ParseError:
                pass
            else:
                node = self.expr(written, at + (f.name,))
                return None if node is None else PendingDuration(node, f, self.doc.span(at + (f.name,)), written)
        if seconds is None or seconds <= 0:
            self.error(f"'{f.name}' must be a positive duration like 100ms, 3s or 2min, or a param, "
                       f"not {short(written)}", at + (f.name,))
            return None
        if not f.least <= seconds <= f.most:
            self.error(f"'{f.name}' must be from {f.least:g} to {f.most:g} seconds, not {short(written)}",
                       at + (f.name,))
            return None
        return seconds


def build_module(doc: Document, sources: SourceCache, tokens: int = limits.TOKENS) -> ModuleDef:
    """Validate and parse one spec Document whose expressions may have ``tokens`` tokens;
    raise SpecError with every problem found."""
    front = Frontend(doc, sources, tokens)
    mod = front.build()
    mod.tokens = front.tokens
    return mod
