"""The functions and constants every spec can use, with their types.

Each visible name maps, per number of arguments, to a type and to the runtime
function (a key of ``scarab.runtime.lib.RT``) that implements it.  ``raises`` marks
the functions that can fail at run time (the code generator guards those).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from ..dsl import types as T


@dataclass(frozen=True)
class Builtin:
    rt: str  # key of runtime.lib.RT
    make: Callable[[], T.Type]  # a fresh instance of the function's type
    raises: bool = False
    doc: str = ""


def _v(kind=None):
    return T.TVar(kind=kind)


def _f(*types):
    return T.Fun(list(types[:-1]), types[-1])


F, I, B, S = T.FLOAT, T.INT, T.BOOL, T.STRING


def _num1():
    n = _v(T.NUMBER)
    return _f(n, n)


def _cmp2():
    c = _v(T.COMPARABLE)
    return _f(c, c, c)


def _cmplist():
    c = _v(T.COMPARABLE)
    return _f(T.List(c), c)


def _map():
    a, b = _v(), _v()
    return _f(_f(a, b), T.List(a), T.List(b))


def _filter():
    a = _v()
    return _f(_f(a, B), T.List(a), T.List(a))


def _fold():
    a, b = _v(), _v()
    return _f(_f(b, a, b), b, T.List(a), b)


def _pred_list():
    a = _v()
    return _f(_f(a, B), T.List(a), B)


def _list_to(ret_of):
    def make():
        a = _v()
        return _f(T.List(a), ret_of(a))
    return make


def _zip():
    a, b = _v(), _v()
    return _f(T.List(a), T.List(b), T.List(T.Tuple(a, b)))


def _n_list():
    a = _v()
    return _f(I, T.List(a), T.List(a))


def _clamp():
    n = _v(T.NUMBER)
    return _f(n, n, n, n)


def _sum():
    n = _v(T.NUMBER)
    return _f(T.List(n), n)


def _concat():
    a = _v()
    return _f(T.List(T.List(a)), T.List(a))


def _member():
    a = _v()
    return _f(a, T.List(a), B)


def _indexed():
    a = _v()
    return _f(T.List(a), T.List(T.Tuple(I, a)))


def _with_default():
    a = _v()
    return _f(a, T.Maybe(a), a)


def _is_just():
    return _f(T.Maybe(_v()), B)


def _show():
    return _f(_v(), S)


def _sort():
    c = _v(T.COMPARABLE)
    return _f(T.List(c), T.List(c))


def _fl(n):
    return lambda: _f(*([F] * (n + 1)))


BUILTINS: dict[str, dict[int, Builtin]] = {
    "sqrt": {1: Builtin("sqrt", _fl(1), True, "square root")},
    "sin": {1: Builtin("sin", _fl(1))}, "cos": {1: Builtin("cos", _fl(1))}, "tan": {1: Builtin("tan", _fl(1))},
    "asin": {1: Builtin("asin", _fl(1), True)}, "acos": {1: Builtin("acos", _fl(1), True)},
    "atan": {1: Builtin("atan", _fl(1))}, "atan2": {2: Builtin("atan2", _fl(2), doc="atan2(y, x)")},
    "hypot": {2: Builtin("hypot", _fl(2))}, "exp": {1: Builtin("exp", _fl(1))},
    "log": {1: Builtin("log", _fl(1), True)},
    "abs": {1: Builtin("abs", _num1)}, "sign": {1: Builtin("sign", _num1)},
    "clamp": {3: Builtin("clamp", _clamp, doc="clamp(lo, hi, x)")},
    "wrap_angle": {1: Builtin("wrap_angle", _fl(1), doc="the same angle in (-pi, pi]")},
    "degrees": {1: Builtin("degrees", _fl(1))}, "radians": {1: Builtin("radians", _fl(1))},
    "min": {1: Builtin("min", _cmplist, True), 2: Builtin("min2", _cmp2)},
    "max": {1: Builtin("max", _cmplist, True), 2: Builtin("max2", _cmp2)},
    "float": {1: Builtin("float", lambda: _f(I, F), doc="an Int as a Float")},
    "round": {1: Builtin("round", lambda: _f(F, I), True)},
    "floor": {1: Builtin("floor", lambda: _f(F, I), True)},
    "ceil": {1: Builtin("ceil", lambda: _f(F, I), True)},
    "truncate": {1: Builtin("truncate", lambda: _f(F, I), True)},
    "len": {1: Builtin("len", _list_to(lambda a: I))},
    "sum": {1: Builtin("sum", _sum)},
    "range": {1: Builtin("range", lambda: _f(I, T.List(I)), True), 2: Builtin("range", lambda: _f(I, I, T.List(I)), True)},
    "zip": {2: Builtin("zip", _zip)},
    "map": {2: Builtin("map", _map, True)}, "filter": {2: Builtin("filter", _filter, True)},
    "fold": {3: Builtin("fold", _fold, True, doc="fold(\\acc, x -> ..., init, xs)")},
    "any": {1: Builtin("any", lambda: _f(T.List(B), B)), 2: Builtin("any2", _pred_list, True)},
    "all": {1: Builtin("all", lambda: _f(T.List(B), B)), 2: Builtin("all2", _pred_list, True)},
    "reverse": {1: Builtin("reverse", _list_to(T.List))}, "sort": {1: Builtin("sort", _sort)},
    "take": {2: Builtin("take", _n_list)}, "drop": {2: Builtin("drop", _n_list)},
    "head": {1: Builtin("head", _list_to(T.Maybe))}, "last": {1: Builtin("last", _list_to(T.Maybe))},
    "concat": {1: Builtin("concat", _concat)}, "member": {2: Builtin("member", _member)},
    "indexed": {1: Builtin("indexed", _indexed)},
    "with_default": {2: Builtin("with_default", _with_default)},
    "is_just": {1: Builtin("is_just", _is_just)},
    "show": {1: Builtin("show", _show)},
}

CONSTANTS: dict[str, tuple[float, T.Type]] = {"pi": (math.pi, F), "tau": (math.tau, F)}
