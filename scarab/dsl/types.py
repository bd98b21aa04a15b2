"""Types and unification, Elm-style: no annotations needed, clear mismatch messages.

``Int``, ``Float``, ``Bool``, ``String``, ``Tag``; ``List a``, ``Maybe a``; tuples;
records (closed ``{x: Float}`` or open ``{x: Float | r}`` while being inferred); functions.
Type variables may carry a *kind* that limits what they can become: ``number`` (Int
or Float; integer literals have this type), ``comparable`` (Int, Float, String),
``appendable`` (String, List).
"""
from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from ..errors import ScarabError

NUMBER = frozenset({"Int", "Float"})
COMPARABLE = frozenset({"Int", "Float", "String", "Tag"})
APPENDABLE = frozenset({"String", "List"})
KIND_NAMES = {NUMBER: "number", COMPARABLE: "comparable", APPENDABLE: "appendable"}

_ids = itertools.count()


class Type:
    pass


@dataclass(eq=False)
class TVar(Type):
    """A type variable: ``ref`` once bound; ``kind`` limits what it may become."""

    kind: frozenset | None = None
    level: int = 0
    ref: Type | None = None
    id: int = field(default_factory=lambda: next(_ids))


@dataclass(eq=False)
class TCon(Type):
    """A named type and its arguments: ``Int``, ``List a``, a tuple, a function."""

    name: str  # Int Float Bool String Tag List Maybe Tuple Fun
    args: tuple = ()


@dataclass(eq=False)
class TRecord(Type):
    """A record type: its fields, and a row variable while it is open."""

    fields: dict
    row: TVar | None = None  # None: closed


INT, FLOAT, BOOL, STRING, TAG = (TCon(n) for n in ("Int", "Float", "Bool", "String", "Tag"))
BASE = {"Int": INT, "Float": FLOAT, "Bool": BOOL, "String": STRING, "Tag": TAG}


def List(t: Type) -> TCon:  # noqa: N802 - reads like the type
    return TCon("List", (t,))


def Maybe(t: Type) -> TCon:  # noqa: N802
    return TCon("Maybe", (t,))


def Tuple(*items: Type) -> TCon:  # noqa: N802
    return TCon("Tuple", tuple(items))


def Fun(params: list[Type] | tuple, ret: Type) -> TCon:  # noqa: N802
    return TCon("Fun", tuple(params) + (ret,))


class UnifyError(ScarabError):
    """Two types that cannot be the same; ``detail`` says which parts disagree.

    For a record field one side has and the other lacks, ``field`` is its name and
    ``fields`` the other side's fields (so the message can guess the one meant).
    """

    def __init__(self, left: Type, right: Type, detail: str = "", field: str | None = None,
                 fields: tuple[str, ...] = ()):
        super().__init__(detail)
        self.left, self.right, self.detail = left, right, detail
        self.field, self.fields = field, fields


def prune(t: Type) -> Type:
    """Follow bound variables to the representative type (with path compression)."""
    while isinstance(t, TVar) and t.ref is not None:
        if isinstance(t.ref, TVar) and t.ref.ref is not None:
            t.ref = t.ref.ref
        t = t.ref
    return t


def _occurs(v: TVar, t: Type) -> bool:
    t = prune(t)
    if t is v:
        return True
    if isinstance(t, TCon):
        return any(_occurs(v, a) for a in t.args)
    if isinstance(t, TRecord):
        return any(_occurs(v, a) for a in t.fields.values()) or (t.row is not None and _occurs(v, t.row))
    return False


def _adjust_levels(t: Type, level: int) -> None:
    t = prune(t)
    if isinstance(t, TVar):
        t.level = min(t.level, level)
    elif isinstance(t, TCon):
        for a in t.args:
            _adjust_levels(a, level)
    elif isinstance(t, TRecord):
        for a in t.fields.values():
            _adjust_levels(a, level)
        if t.row is not None:
            _adjust_levels(t.row, level)


def _bind(v: TVar, t: Type, left: Type, right: Type) -> None:
    if _occurs(v, t):
        raise UnifyError(left, right, "a value cannot contain itself (infinite type)")
    if v.kind is not None:
        if isinstance(t, TVar):
            kind = v.kind if t.kind is None else v.kind & t.kind
            if not kind:
                raise UnifyError(left, right, f"no type is both {KIND_NAMES.get(v.kind, 'such')} and {KIND_NAMES.get(t.kind, 'such')}")
            t.kind = kind
        elif not (isinstance(t, TCon) and t.name in v.kind):
            raise UnifyError(left, right, f"a {KIND_NAMES.get(v.kind, 'constrained')} type is needed here")
    _adjust_levels(t, v.level)
    v.ref = t


def unify(a: Type, b: Type) -> None:
    """Make ``a`` and ``b`` the same type, or raise UnifyError."""
    x, y = prune(a), prune(b)
    if x is y:
        return
    if isinstance(x, TVar):
        _bind(x, y, a, b)
        return
    if isinstance(y, TVar):
        _bind(y, x, a, b)
        return
    if isinstance(x, TCon) and isinstance(y, TCon):
        if x.name != y.name or len(x.args) != len(y.args):
            detail = ""
            if x.name == y.name == "Tuple":
                detail = f"a tuple of {len(x.args)} is not a tuple of {len(y.args)}"
            elif x.name == y.name == "Fun":
                detail = f"a function of {len(x.args) - 1} arguments is not one of {len(y.args) - 1}"
            raise UnifyError(a, b, detail)
        for p, q in zip(x.args, y.args):
            try:
                unify(p, q)
            except UnifyError as exc:
                raise UnifyError(a, b, exc.detail or f"{show(p)} is not {show(q)}", exc.field, exc.fields) from None
        return
    if isinstance(x, TRecord) and isinstance(y, TRecord):
        _unify_records(x, y, a, b)
        return
    raise UnifyError(a, b)


def _unify_records(x: TRecord, y: TRecord, a: Type, b: Type) -> None:
    # a row may have been bound already (to a record, or to another row): unify the flattened records
    x, y = TRecord(*record_fields(x)), TRecord(*record_fields(y))
    for name in sorted(x.fields.keys() & y.fields.keys()):  # sorted: the same message in every process
        try:
            unify(x.fields[name], y.fields[name])
        except UnifyError as exc:
            raise UnifyError(a, b, f"field '{name}': {exc.detail or show(x.fields[name]) + ' is not ' + show(y.fields[name])}",
                             exc.field, exc.fields) from None
    only_x = {k: v for k, v in x.fields.items() if k not in y.fields}
    only_y = {k: v for k, v in y.fields.items() if k not in x.fields}
    if only_x and y.row is None:
        name = sorted(only_x)[0]
        raise UnifyError(a, b, f"field '{name}' is not in {show(y)}", name, tuple(record_fields(y)[0]))
    if only_y and x.row is None:
        name = sorted(only_y)[0]
        raise UnifyError(a, b, f"field '{name}' is not in {show(x)}", name, tuple(record_fields(x)[0]))
    if x.row is None and y.row is None:
        return
    # open rows: each side's row takes the other side's extra fields
    if x.row is not None and y.row is not None:
        rest = TVar(level=min(x.row.level, y.row.level))
        if x.row is y.row:
            if only_x or only_y:
                raise UnifyError(a, b, "records differ")
            return
        _bind(x.row, TRecord(dict(only_y), rest), a, b)
        _bind(y.row, TRecord(dict(only_x), rest), a, b)
    elif x.row is not None:
        _bind(x.row, TRecord(dict(only_y), None), a, b)
    else:
        _bind(y.row, TRecord(dict(only_x), None), a, b)


def record_fields(t: Type) -> tuple[dict, TVar | None]:
    """All known fields of a (possibly open, possibly extended) record type, and its row."""
    t = prune(t)
    fields: dict = {}
    while isinstance(t, TRecord):
        fields.update(t.fields)
        if t.row is None:
            return fields, None
        t = prune(t.row)
    return fields, t if isinstance(t, TVar) else None


# ---- display ---------------------------------------------------------------
def show(t: Type, names: dict | None = None) -> str:
    """A type as users write it: ``List (Int, Float)``, ``{x: Float}``, ``number``."""
    names = {} if names is None else names
    t = prune(t)
    if isinstance(t, TVar):
        if t.kind is not None:  # by its kind alone: "number", as the docs write it
            return KIND_NAMES.get(t.kind, "t")
        if t.id not in names:
            plain = sum(1 for v in names.values() if len(v) == 1)
            names[t.id] = "abcdefghijklmnopqrstuvwxyz"[plain % 26]
        return names[t.id]
    if isinstance(t, TRecord):
        fields, row = record_fields(t)
        inner = ", ".join(f"{k}: {show(v, names)}" for k, v in sorted(fields.items()))
        if row is not None:
            return "{" + inner + (", " if inner else "") + "..." + "}"
        return "{" + inner + "}"
    if t.name == "Tuple":
        return "(" + ", ".join(show(a, names) for a in t.args) + ")"
    if t.name == "Fun":
        params = ", ".join(show(a, names) for a in t.args[:-1])
        return f"({params}) -> {show(t.args[-1], names)}"
    if not t.args:
        return t.name
    parts = []
    for a in t.args:
        s = show(a, names)
        pa = prune(a)
        if isinstance(pa, TCon) and pa.args and pa.name not in ("Tuple",):
            s = f"({s})"
        parts.append(s)
    return t.name + " " + " ".join(parts)


def show_pair(a: Type, b: Type) -> tuple[str, str]:
    """Show two types with one naming of their variables."""
    names: dict = {}
    return show(a, names), show(b, names)


# ---- generalisation (for functions declared under `functions:`) -------------
@dataclass
class Scheme:
    """A generalised type: ``type`` with ``vars`` standing for fresh ones at every use."""

    vars: list
    type: Type


def generalize(t: Type, level: int) -> Scheme:
    found: list = []

    def visit(u: Type) -> None:
        u = prune(u)
        if isinstance(u, TVar):
            if u.level > level and u not in found:
                found.append(u)
        elif isinstance(u, TCon):
            for a in u.args:
                visit(a)
        elif isinstance(u, TRecord):
            for a in u.fields.values():
                visit(a)
            if u.row is not None:
                visit(u.row)

    visit(t)
    return Scheme(found, t)


def instantiate(s: Scheme, level: int) -> Type:
    mapping = {v.id: TVar(kind=prune(v).kind if isinstance(prune(v), TVar) else None, level=level) for v in s.vars}

    def copy(u: Type) -> Type:
        u = prune(u)
        if isinstance(u, TVar):
            return mapping.get(u.id, u)
        if isinstance(u, TCon):
            return TCon(u.name, tuple(copy(a) for a in u.args)) if u.args else u
        if isinstance(u, TRecord):
            return TRecord({k: copy(v) for k, v in u.fields.items()}, copy(u.row) if u.row is not None else None)
        return u

    return copy(s.type)


def from_syntax(node) -> Type:
    """Turn the parser's type tuples into a Type; raise ValueError with a message."""
    kind = node[0]
    if kind == "con":
        _, name, args, _pos = node
        arity = {"List": 1, "Maybe": 1}
        if name in BASE:
            if args:
                raise ValueError(f"{name} takes no type arguments")
            return BASE[name]
        if name in arity:
            if len(args) != arity[name]:
                raise ValueError(f"{name} takes {arity[name]} type argument, e.g. {name} Int")
            return TCon(name, tuple(from_syntax(a) for a in args))
        raise ValueError(f"unknown type '{name}'; types are Int, Float, Bool, String, Tag, List a, Maybe a, tuples and records")
    if kind == "tuple":
        return Tuple(*(from_syntax(a) for a in node[1]))
    if kind == "record":
        fields = {}
        for name, t in node[1]:
            if name in fields:
                raise ValueError(f"field '{name}' appears twice")
            fields[name] = from_syntax(t)
        return TRecord(fields)
    raise ValueError(f"bad type {node!r}")


def parse_type(text: str) -> Type:
    """Parse a type written in a spec (``List Int``); raise ValueError or ParseError."""
    from .parser import parse_type_text

    return from_syntax(parse_type_text(text))


def resolve_defaults(t: Type) -> None:
    """Give every leftover ``number`` variable the type Int (Elm's default for literals)."""
    t = prune(t)
    if isinstance(t, TVar):
        if t.kind is not None and "Int" in t.kind:
            t.ref = INT
        elif t.kind == APPENDABLE:
            t.ref = STRING
    elif isinstance(t, TCon):
        for a in t.args:
            resolve_defaults(a)
    elif isinstance(t, TRecord):
        for a in t.fields.values():
            resolve_defaults(a)
        if t.row is not None:
            resolve_defaults(t.row)


# ---- signatures of library functions -----------------------------------------
_SIG_TOKEN = re.compile(r"\s*(->|[A-Za-z_][A-Za-z0-9_]*|[(),])")
_KINDS = {"number": NUMBER, "comparable": COMPARABLE, "appendable": APPENDABLE}


def signature(text: str, opaque: frozenset[str] = frozenset()) -> Type:
    """The type of a library function written ``Mesh -> Float -> Maybe (Float, List (Int, Int))``.

    Arrows separate the parameters from the result (``a -> b -> c`` takes two); a
    function argument is in parentheses (``(c -> Bool)``).  Lower-case names are type
    variables, one per name (``number``, ``comparable`` and ``appendable`` have those
    kinds); ``opaque`` names values the language only passes around (``Mesh``).

    Raises:
        ValueError: text that is not such a type.
    """
    toks = [m.group(1) for m in _SIG_TOKEN.finditer(text)]
    if "".join(toks) != re.sub(r"\s+", "", text):
        raise ValueError(f"not a type: {text!r}")
    pos = 0
    names: dict[str, TVar] = {}

    def peek() -> str | None:
        return toks[pos] if pos < len(toks) else None

    def take(want: str | None = None) -> str:
        nonlocal pos
        t = peek()
        if t is None or (want is not None and t != want):
            raise ValueError(f"not a type: {text!r} (expected {want or 'more'} at token {pos + 1})")
        pos += 1
        return t

    def arrows() -> Type:
        parts = [applied()]
        while peek() == "->":
            take()
            parts.append(applied())
        return parts[0] if len(parts) == 1 else Fun(parts[:-1], parts[-1])

    def applied() -> Type:
        if peek() in ("List", "Maybe"):
            name = take()
            return TCon(name, (atom(),))
        return atom()

    def atom() -> Type:
        t = take()
        if t == "(":
            items = [arrows()]
            while peek() == ",":
                take()
                items.append(arrows())
            take(")")
            return items[0] if len(items) == 1 else Tuple(*items)
        if t in BASE:
            return BASE[t]
        if t in opaque:
            return TCon(t)
        if t[:1].islower():
            return names.setdefault(t, TVar(kind=_KINDS.get(t)))
        raise ValueError(f"unknown type '{t}' in {text!r}")

    out = arrows()
    if pos != len(toks):
        raise ValueError(f"not a type: {text!r} (left over from token {pos + 1})")
    return out
