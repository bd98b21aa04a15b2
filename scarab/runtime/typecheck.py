"""Check and convert JSON values against Scarab types written as text (no compiler needed)."""
from __future__ import annotations

import re
import sys
from functools import lru_cache
from typing import Any

from .. import limits
from ..errors import ScarabError
from .values import Just

_INT_MAX = 10 ** limits.INT_DIGITS
_FLOAT_MAX = sys.float_info.max  # finite, and an Int past it has no Float


class EventsError(ScarabError, ValueError):
    """A bad event value, or a bad line in an events file or a log: ``path:line: message``
    (and what to do, ``hint``, when there is more to say)."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.hint = hint

    def render(self) -> str:
        return f"error: {self}" + (f"\n  hint: {self.hint}" if self.hint else "")


_TOKEN = re.compile(r"\s*(?:([A-Za-z_][A-Za-z0-9_]*|[(){},:]|\.\.\.|->)|(\S))")


@lru_cache(maxsize=256)
def parse(text: str):
    """The types plans write (``List Int``, ``{x: Float}``, ``(Int, Bool)``) as nested tuples.

    Raises:
        ValueError: ``text`` is not such a type (a plan damaged or from elsewhere).
    """
    if not isinstance(text, str):
        raise ValueError(f"not a type: {text!r}")
    toks = []
    for m in _TOKEN.finditer(text):
        if m.group(2) is not None:
            raise ValueError(f"not a type: {text!r}")
        toks.append(m.group(1))
    pos = 0

    def peek():
        return toks[pos] if pos < len(toks) else None

    def take(want: str | None = None):
        nonlocal pos
        t = peek()
        if t is None or (want is not None and t != want):
            raise ValueError(f"not a type: {text!r}")
        pos += 1
        return t

    def atom():
        t = take()
        if t == "(":
            items = [typ()] if peek() != ")" else []
            while peek() == ",":
                take()
                items.append(typ())
            take(")")
            if peek() == "->":  # a function (in a list of them, say): no value to check
                take()
                typ()
                return ("function",)
            if not items:
                raise ValueError(f"not a type: {text!r}")
            return items[0] if len(items) == 1 else ("tuple", tuple(items))
        if t == "{":
            fields = []
            while peek() not in ("}", "..."):
                name = take()
                if not name[:1].isalpha() and name[:1] != "_":
                    raise ValueError(f"not a type: {text!r}")
                take(":")
                fields.append((name, typ()))
                if peek() == ",":
                    take()
            if peek() == "...":  # a record known to have at least these fields
                take()
            take("}")
            return ("record", tuple(fields))
        if t[:1].isalpha() or t[:1] == "_":  # a base type, a library's (Mesh), or a type variable
            return (t,)
        raise ValueError(f"not a type: {text!r}")

    def typ():
        t = peek()
        if t in ("List", "Maybe"):
            take()
            return (t, atom())
        return atom()

    try:
        result = typ()
    except RecursionError:
        raise ValueError("not a type: it nests too deeply") from None
    if pos != len(toks):
        raise ValueError(f"not a type: {text!r}")
    return result


def check_value(value: Any, type_text: str, where: str) -> Any:
    """``value`` (JSON) as the runtime value of ``type_text``; EventsError saying what is wrong.

    Values are held to the limits of values computed at run time (``limits.INT_DIGITS``,
    ``limits.ITEMS``) and Floats are finite.
    """
    try:
        t = parse(type_text)
    except ValueError as exc:
        raise EventsError(f"{where}: {exc}") from None
    return _conv(value, t, where)


def short(v: Any) -> str:
    """A JSON value for a message, cut to a readable length."""
    if isinstance(v, int) and not isinstance(v, bool) and not -10**40 < v < 10**40:
        return "a number of more than 40 digits"
    try:
        text = repr(v)
    except (ValueError, RecursionError):
        text = f"a {type(v).__name__}"
    return text if len(text) <= 60 else text[:57] + "..."


def _conv(v: Any, t: tuple, where: str) -> Any:
    k = t[0]
    if k == "Int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise EventsError(f"{where}: expected an Int, got {short(v)}")
        if not -_INT_MAX < v < _INT_MAX:
            raise EventsError(f"{where}: an Int has at most {limits.INT_DIGITS:,} digits, got {short(v)}")
        return v
    if k == "Float":
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not -_FLOAT_MAX <= v <= _FLOAT_MAX:
            raise EventsError(f"{where}: expected a Float, got {short(v)}")
        return float(v)
    if k == "Bool":
        if not isinstance(v, bool):
            raise EventsError(f"{where}: expected true or false, got {short(v)}")
        return v
    if k in ("String", "Tag"):
        if not isinstance(v, str):
            raise EventsError(f"{where}: expected a string, got {short(v)}")
        if len(v) > limits.ITEMS:
            raise EventsError(f"{where}: a string has at most {limits.ITEMS:,} characters, got {len(v):,}")
        return v
    if k == "List":
        if not isinstance(v, list):
            raise EventsError(f"{where}: expected a list, got {short(v)}")
        if len(v) > limits.ITEMS:
            raise EventsError(f"{where}: a list has at most {limits.ITEMS:,} items, got {len(v):,}")
        return [_conv(x, t[1], where) for x in v]
    if k == "Maybe":
        return None if v is None else Just(_conv(v, t[1], where))
    if k == "tuple":
        if not isinstance(v, list) or len(v) != len(t[1]):
            raise EventsError(f"{where}: expected a list of {len(t[1])} items (a tuple), got {short(v)}")
        return tuple(_conv(x, s, where) for x, s in zip(v, t[1]))
    if k == "record":
        names = [n for n, _ in t[1]]
        if not isinstance(v, dict) or set(v) != set(names):
            raise EventsError(f"{where}: expected an object with fields {', '.join(names)}, got {short(v)}")
        return {n: _conv(v[n], s, where) for n, s in t[1]}
    return v  # a type variable: any JSON value
