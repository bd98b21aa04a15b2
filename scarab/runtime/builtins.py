"""Built-in functions, one table: name, type, whether it can fail, runtime function, fast form.

Every function generated code may call is an entry of ``TABLE``, and nothing else is
(``RT``, the allow-list handed to generated code, is made from it).  An entry says:

- ``rt``: the runtime name, what the plan's IR calls (``["call_rt", "sqrt", [x]]``);
- ``run``: the *checked* function: when it fails it raises ``EvalError`` in words;
- ``name`` and ``type``: what specs call it, and its type (a tuple for overloads by
  arity).  Entries without a name are the helpers of operators (``/`` is ``div``) and
  of the IR (``Just``); their type is that of the operands they take;
- ``fails``: when it can fail, in words, or None when it cannot fail on values of its
  type.  The code generator guards every expression that calls an entry that can fail
  (``may_raise``); a test probes every entry over values of its type, so an entry that
  fails but does not say so is caught;
- ``fast``: its *fast form* in event functions, which fails exactly when ``run`` does:
  Python text (``inline("({0} / {1})")`` for ``div``) or a call of ``twin``, the
  unchecked function (``math.sqrt`` for ``sqrt``; ``call_twin``).  When it fails, the
  program runs the node's explainer, the checked form over the same values, for the
  words;
- ``float_rt``: the entry to call instead when the result is a Float (``sum``).

Types use ``scarab.dsl.types``; the type variables below (``a``, ``number``...) stand
for fresh ones at every use.  A library function (a path planner, say) is one more
entry: its implementation, its name and its type, records and functions included; the
navigation library's (``scarab.lib.navigation``) are added from its own list, with
their opaque types (``Mesh``, ``Points``), and their failures turned into ``EvalError``.
This module imports neither the compiler nor lark, networkx or pydantic: plans run
with it alone.
"""
# no ``from __future__ import annotations``: NamedTuple would compile every string annotation
import math
import re
from typing import Any, Callable, NamedTuple, Optional, Union

from .. import limits
from ..dsl import types as T
from ..errors import ScarabError
from ..lib import navigation
from . import lib as L
from .lib import EvalError
from .values import Just

#: a fast form, ``fast(E, entry, args)``: the call as fast Python text (``E``, the code
#: generator's ExprWriter, writes the arguments), or None to call ``run``
FastForm = Callable[..., Optional[str]]


class Builtin(NamedTuple):
    """One entry of the table (see the module)."""

    rt: str
    run: Callable[..., Any]
    name: str | None = None
    type: Union[T.Type, tuple, None] = None  # a tuple: one type per arity
    fails: str | None = None
    fast: FastForm | None = None
    twin: Callable[..., Any] | None = None  # the unchecked function a fast form calls, as ``RT["fast_<rt>"]``
    float_rt: str | None = None
    doc: str = ""
    work: bool = False  # it goes through lists, counting their items towards the tick's work

    def overloads(self) -> "dict[int, Overload]":
        """The entry by number of arguments."""
        types = () if self.type is None else self.type if isinstance(self.type, tuple) else (self.type,)
        return {len(t.args) - 1: Overload(self, t) for t in types}

    def types(self) -> list[T.Type]:
        """Fresh instances of its types, one per arity."""
        return [o.make() for o in self.overloads().values()]


class Overload(NamedTuple):
    """One spelling of a built-in: ``min(xs)`` or ``min(a, b)``."""

    entry: Builtin
    type: T.Type  # written with the table's type variables, which stand for fresh ones

    @property
    def rt(self) -> str:
        return self.entry.rt

    def make(self) -> T.Type:
        """A fresh instance of the function's type."""
        return T.instantiate(T.generalize(self.type, -1), 0)


# ---- fast forms ----------------------------------------------------------------------
def inline(text: str) -> FastForm:
    """Python text over the arguments, each written once: ``inline("({0} / {1})")``."""
    arity = len(set(re.findall(r"\{(\d+)\}", text)))

    def write(E, entry, args):
        return text.format(*(E(a) for a in args)) if len(args) == arity else None
    return write


def call_twin(E, entry: Builtin, args: list) -> Optional[str]:
    """A call of the entry's unchecked ``twin``."""
    if len(args) not in entry.overloads():
        return None
    return f"{E.rt('fast_' + entry.rt)}({', '.join(E(x) for x in args)})"


def _power(int_power: bool) -> FastForm:
    """``x ^ 2`` as ``x * x`` (an Int square checked against the Int limit, like ``*``)."""
    def write(E, entry, args):
        if len(args) != 2 or E.form(args[1]) != "lit":
            return None
        k = args[1][1]
        if isinstance(k, bool) or k not in (2, 2.0):
            return None
        if E.simple(args[0]):
            x = E(args[0])
            square = f"{x} * {x}"
        else:
            t = E.fresh()
            square = f"({t} := {E(args[0])}) * {t}"
        return f"{E.rt('fits')}({square})" if int_power else f"({square})"
    return write


def _fits(E, entry, args) -> Optional[str]:
    """``fits(x)`` inline: ``x`` when within the Int limit, else the checked call (which fails)."""
    if len(args) != 1:
        return None
    t = E.fresh()
    lo, hi = E.const(f"-10 ** {limits.INT_DIGITS}"), E.const(f"10 ** {limits.INT_DIGITS}")
    return f"({t} if {lo} < ({t} := {E.arg(args[0])}) < {hi} else {E.rt('fits')}({t}))"


def _pick(op: str) -> FastForm:
    """``min(a, b)``/``max(a, b)`` of two cheap operands, inline."""
    def write(E, entry, args):
        if len(args) != 2 or not (E.simple(args[0]) and E.simple(args[1])):
            return None
        x, y = E(args[0]), E(args[1])
        # exactly what the builtins return: the first of equals, NaN as they treat it
        return f"({y} if {y} {op} {x} else {x})"
    return write


# ---- the entries ---------------------------------------------------------------------
def fn(*types: T.Type) -> T.Type:
    """The type of a function: ``fn(Int, List(a), Maybe(a))`` is ``(Int, List a) -> Maybe a``."""
    return T.Fun(list(types[:-1]), types[-1])


Int, Float, Bool, String = T.INT, T.FLOAT, T.BOOL, T.STRING
List, Maybe, Tuple = T.List, T.Maybe, T.Tuple
a, b = T.TVar(), T.TVar()
number = T.TVar(kind=T.NUMBER)
comparable = T.TVar(kind=T.COMPARABLE)
appendable = T.TVar(kind=T.APPENDABLE)


def _f(n: int) -> T.Type:
    return fn(*([Float] * (n + 1)))


_DIGITS = f"{limits.INT_DIGITS:,}"
_ITEMS = f"{limits.ITEMS:,}"
_WORK = "when the tick's work runs out"
_APPLIES = "when the function it applies fails, " + _WORK

TABLE: tuple[Builtin, ...] = (
    # math
    Builtin("sqrt", L.sqrt, "sqrt", _f(1), "of a negative number", call_twin, math.sqrt, doc="square root"),
    Builtin("sin", L.domain(math.sin, "sin"), "sin", _f(1), "of an infinity", call_twin, math.sin),
    Builtin("cos", L.domain(math.cos, "cos"), "cos", _f(1), "of an infinity", call_twin, math.cos),
    Builtin("tan", L.domain(math.tan, "tan"), "tan", _f(1), "of an infinity", call_twin, math.tan),
    Builtin("asin", L.domain(math.asin, "asin"), "asin", _f(1), "outside -1..1"),
    Builtin("acos", L.domain(math.acos, "acos"), "acos", _f(1), "outside -1..1"),
    Builtin("atan", math.atan, "atan", _f(1)),
    Builtin("atan2", math.atan2, "atan2", _f(2), doc="atan2(y, x)"),
    Builtin("hypot", math.hypot, "hypot", _f(2)),
    Builtin("exp", L.exp, "exp", _f(1)),
    Builtin("log", L.log, "log", _f(1), "of a number that is not positive", call_twin, math.log),
    Builtin("abs", abs, "abs", fn(number, number)),
    Builtin("sign", L.sign, "sign", fn(number, number)),
    Builtin("clamp", L.clamp, "clamp", fn(number, number, number, number), doc="clamp(lo, hi, x)"),
    Builtin("wrap_angle", L.domain(L.wrap_angle, "wrap_angle"), "wrap_angle", _f(1), "of an infinity",
            call_twin, L.wrap_angle, doc="the same angle in (-pi, pi]"),
    Builtin("degrees", math.degrees, "degrees", _f(1)),
    Builtin("radians", math.radians, "radians", _f(1)),
    Builtin("min", L.min_of, "min", fn(List(comparable), comparable), "of an empty list"),
    Builtin("max", L.max_of, "max", fn(List(comparable), comparable), "of an empty list"),
    Builtin("min2", min, "min", fn(comparable, comparable, comparable), fast=_pick("<")),
    Builtin("max2", max, "max", fn(comparable, comparable, comparable), fast=_pick(">")),
    Builtin("float", L.to_float, "float", fn(Int, Float), "of an Int too large for a Float", call_twin, float,
            doc="an Int as a Float"),
    Builtin("round", L.round_half_away, "round", fn(Float, Int), "of infinity or NaN"),
    Builtin("floor", L.to_int(math.floor, "floor"), "floor", fn(Float, Int), "of infinity or NaN"),
    Builtin("ceil", L.to_int(math.ceil, "ceil"), "ceil", fn(Float, Int), "of infinity or NaN"),
    Builtin("truncate", L.to_int(math.trunc, "truncate"), "truncate", fn(Float, Int), "of infinity or NaN"),
    # lists: what goes through one counts its items towards the tick's work (``lib.charge``)
    Builtin("len", len, "len", fn(List(a), Int)),
    Builtin("sum", L.sum_int, "sum", fn(List(number), number), _WORK + f", or an Int of more than {_DIGITS} digits",
            float_rt="sumf", work=True),
    Builtin("sumf", L.sum_float, type=fn(List(Float), Float), fails=_WORK, work=True),
    Builtin("range", L.range_of, "range", (fn(Int, List(Int)), fn(Int, Int, List(Int))),
            f"for more than {L.MAX_RANGE:,} numbers, " + _WORK, work=True),
    Builtin("zip", L.linear(lambda xs, ys: list(zip(xs, ys))), "zip", fn(List(a), List(b), List(Tuple(a, b))), _WORK, work=True),
    Builtin("map", L.map_of, "map", fn(fn(a, b), List(a), List(b)), _APPLIES, work=True),
    Builtin("filter", L.filter_of, "filter", fn(fn(a, Bool), List(a), List(a)), _APPLIES, work=True),
    Builtin("fold", L.fold, "fold", fn(fn(b, a, b), b, List(a), b), _APPLIES, doc="fold(\\acc, x -> ..., init, xs)", work=True),
    Builtin("any", L.linear(any), "any", fn(List(Bool), Bool), _WORK, work=True),
    Builtin("all", L.linear(all), "all", fn(List(Bool), Bool), _WORK, work=True),
    Builtin("any2", L.any_of, "any", fn(fn(a, Bool), List(a), Bool), _APPLIES, work=True),
    Builtin("all2", L.all_of, "all", fn(fn(a, Bool), List(a), Bool), _APPLIES, work=True),
    Builtin("reverse", L.linear(lambda xs: xs[::-1]), "reverse", fn(List(a), List(a)), _WORK, work=True),
    Builtin("sort", L.linear(sorted), "sort", fn(List(comparable), List(comparable)), _WORK, work=True),
    Builtin("take", L.linear(lambda n, xs: xs[:max(n, 0)]), "take", fn(Int, List(a), List(a)), _WORK, work=True),
    Builtin("drop", L.linear(lambda n, xs: xs[max(n, 0):]), "drop", fn(Int, List(a), List(a)), _WORK, work=True),
    Builtin("head", L.head, "head", fn(List(a), Maybe(a))),
    Builtin("last", L.last, "last", fn(List(a), Maybe(a))),
    Builtin("concat", L.concat, "concat", fn(List(List(a)), List(a)), f"for more than {_ITEMS} items, " + _WORK, work=True),
    Builtin("member", L.linear(lambda x, xs: x in xs), "member", fn(a, List(a), Bool), _WORK, work=True),
    Builtin("indexed", L.linear(lambda xs: list(enumerate(xs))), "indexed", fn(List(a), List(Tuple(Int, a))), _WORK, work=True),
    # maybe, strings
    Builtin("Just", Just, type=fn(a, Maybe(a))),
    Builtin("with_default", L.with_default, "with_default", fn(a, Maybe(a), a)),
    Builtin("is_just", lambda m: m is not None, "is_just", fn(Maybe(a), Bool)),
    Builtin("show", L.show_value, "show", fn(a, String), f"for a text of more than {_ITEMS} characters, " + _WORK, work=True),
    # the operators that can fail
    Builtin("div", L.div, None, _f(2), "by zero", inline("({0} / {1})")),
    Builtin("idiv", L.idiv, None, fn(Int, Int, Int), "by zero", inline("({0} // {1})")),
    Builtin("mod", L.mod, None, fn(number, number, number), "by zero", inline("({0} % {1})")),
    Builtin("ipow", L.ipow, None, fn(Int, Int, Int), f"to a negative power, or past {_DIGITS} digits",
            _power(int_power=True)),
    Builtin("fpow", L.fpow, None, _f(2), "0.0 to a negative power, or a negative number to a fractional one",
            _power(int_power=False)),
    Builtin("index", L.index, None, fn(List(a), Int, a), "out of range", inline("{0}[{1}]")),
    # a robot's motors: a wheel speed that is not finite is a fault where motors is written
    Builtin("wheel_speeds", L.wheel_speeds, None, fn(T.TRecord({"left": number, "right": number}),
                                                     T.TRecord({"left": number, "right": number})),
            "for a wheel speed that is infinite or NaN"),
    # Ints computed by + - * are checked against the limit (the plan wraps them: fits(a * b + c))
    Builtin("fits", L.fits, None, fn(Int, Int), f"for an Int of more than {_DIGITS} digits", _fits),
    Builtin("append", L.append, None, fn(appendable, appendable, appendable), f"past {_ITEMS} items, " + _WORK,
            work=True),
)

#: what a library function that can fail says of it (docs/library.md has each one's cases)
LIBRARY_FAILS = "on arguments it cannot take (docs/library.md says which)"


def _in_words(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn``, its failures (a library's ``ScarabError``, in words) as the table's ``EvalError``."""
    def checked(*args):
        try:
            return fn(*args)
        except EvalError:
            raise
        except ScarabError as exc:
            raise EvalError(str(exc)) from None
    checked.__name__ = getattr(fn, "__name__", "checked")
    return checked


def _opaque_checked(name: str, fn: Callable[..., Any], at: list[tuple[int, str]]) -> Callable[..., Any]:
    """``fn``, refusing in words an argument at ``at`` (position, opaque type) that is not a
    value of that type: the zero a signal of the type holds when its init failed."""
    classes = navigation.CLASSES

    def checked(*args):
        for i, kind in at:
            if not isinstance(args[i], classes[kind]):
                raise EvalError(f"{name}: argument {i + 1} is not a {kind}: the signal that should hold "
                                f"one has none (did its init fail?)")
        return fn(*args)
    checked.__name__ = getattr(fn, "__name__", "checked")
    return checked


def _library() -> tuple[Builtin, ...]:
    """The navigation library's functions (``scarab.lib.navigation.FUNCTIONS``) as entries.
    One with an opaque argument (``Mesh``, ``Points``) also fails on a value that is not one."""
    opaque = frozenset(navigation.OPAQUE)
    run = navigation.builtins(Just)
    out = []
    for name, text, _, _, fails in navigation.FUNCTIONS:
        sig = T.signature(text, opaque)
        at = [(i, a.name) for i, a in enumerate(sig.args[:-1]) if isinstance(a, T.TCon) and a.name in opaque]
        fn = _in_words(run[name]) if fails else run[name]
        out.append(Builtin(name, _opaque_checked(name, fn, at) if at else fn, name, sig,
                           LIBRARY_FAILS if fails or at else None))
    return tuple(out)


TABLE += _library()

#: the entries by runtime name
BY_RT: dict[str, Builtin] = {e.rt: e for e in TABLE}
#: what specs can call: name -> number of arguments -> the entry's overload
BY_NAME: dict[str, dict[int, Overload]] = {}
for _e in TABLE:
    if _e.name is not None:
        for _arity, _o in _e.overloads().items():
            BY_NAME.setdefault(_e.name, {})[_arity] = _o
#: the constants specs can name: value and type
CONSTANTS: dict[str, tuple[float, T.Type]] = {"pi": (math.pi, Float), "tau": (math.tau, Float)}

#: the allow-list handed to generated code: every runtime function, checked and fast
RT: dict[str, Any] = {e.rt: e.run for e in TABLE}
RT.update({"fast_" + e.rt: e.twin for e in TABLE if e.twin is not None})
RT["tick"] = L.tick  # each event of a plan whose built-ins count work starts with it
