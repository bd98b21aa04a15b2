"""The checked runtime functions behind the built-ins and the operators that can fail.

They raise ``EvalError`` with a message in words, which the engine reports with the
spec location of the signal being computed.  Which of them generated code may call,
with which types, and in which fast form, is the table of ``scarab.runtime.builtins``.
"""
from __future__ import annotations

import math
import threading
from typing import Any, Callable

from .. import limits, robots
from ..errors import ScarabError
from ..robots import OutputError
from .values import Just

_MODEL = robots.get()  # every model takes the same wheel speeds: finite numbers

MAX_RANGE = limits.ITEMS  # lists built at run time stay bounded, so every tick terminates
#: an Int is less than this in size (``limits.INT_DIGITS`` digits at most)
INT_MAX = 10 ** limits.INT_DIGITS


class EvalError(ScarabError):
    """A runtime error inside an expression (division by zero, index out of range...)."""


# ---- the bounds of one tick ------------------------------------------------------------
class _Work(threading.local):
    """What is left of the current tick's work (``limits.TICK_WORK``), per thread."""

    left = limits.TICK_WORK


_work = _Work()


def tick() -> None:
    """Start a tick: the built-ins may go through ``limits.TICK_WORK`` list items until the next."""
    _work.left = limits.TICK_WORK


def charge(n: int) -> None:
    """Count ``n`` items gone through; past the tick's work, an EvalError."""
    left = _work.left - n
    _work.left = left
    if left < 0:
        raise EvalError(f"this tick goes through more than {limits.TICK_WORK:,} list items "
                        "(the most one tick may do)")


def _too_long(xs, n: int) -> EvalError:
    what = "a string of {:,} characters" if isinstance(xs, str) else "a list of {:,} items"
    return EvalError(f"{what.format(n)} is longer than the limit of {limits.ITEMS:,}")


def items(xs):
    """A list or string built at run time, if it is within ``limits.ITEMS``; charged to the tick."""
    n = len(xs)
    if n > limits.ITEMS:
        raise _too_long(xs, n)
    charge(n)
    return xs


def fits(n: int) -> int:
    """An Int computed by ``+ - *`` (or a sum), if it has at most ``limits.INT_DIGITS`` digits."""
    if -INT_MAX < n < INT_MAX:
        return n
    raise EvalError(f"an Int of {number(n)} has more than {limits.INT_DIGITS:,} digits, the most an Int may have")


def number(n) -> str:
    """A number for a message: an Int too long to write by its size (``about 10^400``)."""
    if isinstance(n, int) and not isinstance(n, bool) and not -10**18 < n < 10**18:
        return f"about {'-' if n < 0 else ''}10^{_digits(n) - 1}"
    return repr(n)


def _digits(n: int) -> int:
    """How many digits ``n`` has, without writing it (Python writes at most 4,300)."""
    d = max(1, int((abs(n).bit_length() - 1) * 0.30102999566398120) + 1)
    return d + 1 if abs(n) >= 10 ** d else d


def sqrt(x: float) -> float:
    if x < 0:
        raise EvalError(f"sqrt of a negative number ({x!r})")
    return math.sqrt(x)


def log(x: float) -> float:
    if x <= 0:
        raise EvalError(f"log of a number that is not positive ({x!r})")
    return math.log(x)


def domain(fn: Callable[[float], float], name: str) -> Callable[[float], float]:
    def f(x: float) -> float:
        try:
            return fn(x)
        except ValueError:
            raise EvalError(f"{name} is not defined for {x!r}") from None
    return f


def exp(x: float) -> float:
    try:
        return math.exp(x)
    except OverflowError:
        return math.inf


def clamp(lo, hi, x):
    return lo if x < lo else hi if x > hi else x


def min_of(xs):
    if not xs:
        raise EvalError("min of an empty list")
    return min(xs)


def max_of(xs):
    if not xs:
        raise EvalError("max of an empty list")
    return max(xs)


def range_of(a: int, b: int | None = None) -> list[int]:
    lo, hi = (0, a) if b is None else (a, b)
    if hi - lo > MAX_RANGE:
        n = hi - lo
        size = f"{n:,}" if n < 10**18 else number(n)
        raise EvalError(f"range of {size} numbers is longer than the limit of {MAX_RANGE:,}")
    charge(max(hi - lo, 0))
    return list(range(lo, hi))


# the list functions: each charges the items it goes through to the tick
def map_of(f, xs):
    charge(len(xs))
    return [f(x) for x in xs]


def filter_of(f, xs):
    charge(len(xs))
    return [x for x in xs if f(x)]


def any_of(f, xs):
    charge(len(xs))
    return any(f(x) for x in xs)


def all_of(f, xs):
    charge(len(xs))
    return all(f(x) for x in xs)


def concat(xss):
    charge(len(xss))
    return items([x for xs in xss for x in xs])


def append(a, b):
    """``a ++ b`` (strings or lists), within ``limits.ITEMS``."""
    if len(a) + len(b) > limits.ITEMS:
        raise _too_long(a, len(a) + len(b))
    charge(len(a) + len(b))
    return a + b


def linear(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` over a list (its last argument), charged its length."""
    def f(*args):
        charge(len(args[-1]))
        return fn(*args)
    f.__name__ = getattr(fn, "__name__", "linear")
    return f


def sum_int(xs):
    charge(len(xs))
    return fits(sum(xs))


def sum_float(xs):
    charge(len(xs))
    return sum(xs, 0.0)


def wrap_angle(a: float) -> float:
    """The same angle in (-pi, pi]; ValueError for infinities (see ``domain``)."""
    r = math.fmod(a + math.pi, 2 * math.pi)
    if r <= 0:
        r += 2 * math.pi
    return r - math.pi


def round_half_away(x: float) -> int:
    """Round half away from zero (what people expect; Python's round() is banker's)."""
    if not math.isfinite(x):
        raise EvalError(f"cannot round {x!r} to an Int")
    return int(math.floor(x + 0.5)) if x >= 0 else -int(math.floor(-x + 0.5))


def to_int(fn: Callable[[float], float], name: str) -> Callable[[float], int]:
    def f(x: float) -> int:
        if not math.isfinite(x):
            raise EvalError(f"cannot {name} {x!r} to an Int")
        return int(fn(x))
    return f


def to_float(n: int) -> float:
    try:
        return float(n)
    except OverflowError:
        raise EvalError(f"an Int too large for a Float ({number(n)})") from None


def wheel_speeds(motors: dict) -> dict:
    """A robot's ``motors`` output, if each wheel speed is one the robot can take (finite).

    The robot model's rule (``RobotModel.wheel_speed``) decides, so the simulator, the
    driver and this check agree; the value itself is left as computed.
    """
    for wheel in ("left", "right"):
        try:
            _MODEL.wheel_speed(motors[wheel])
        except OutputError as exc:
            raise EvalError(f"motors.{wheel}: {exc}") from None
    return motors


def div(a: float, b: float) -> float:
    if b == 0:
        raise EvalError("division by zero")
    return a / b


def idiv(a: int, b: int) -> int:
    if b == 0:
        raise EvalError("integer division by zero")
    return a // b


def mod(a, b):
    if b == 0:
        raise EvalError("modulo by zero")
    return a % b


def ipow(a: int, b: int) -> int:
    if b < 0:
        raise EvalError(f"an Int raised to a negative power ({number(a)}^{number(b)}); use Floats")
    if a in (0, 1, -1):
        return a ** (b % 2 + 2 if b > 1 else b)  # 0, 1 or -1 to any power: no need to compute it
    if b > 10_000 or (abs(a).bit_length() - 1) * b * 0.30103 >= limits.INT_DIGITS:
        raise EvalError(f"{number(a)}^{number(b)} has more than {limits.INT_DIGITS:,} digits, "
                        "the most an Int may have")
    return fits(a ** b)


def fpow(a: float, b: float) -> float:
    try:
        r = a ** b
    except ZeroDivisionError:
        raise EvalError("0.0 raised to a negative power") from None
    except OverflowError:
        return math.inf
    if isinstance(r, complex):
        raise EvalError(f"a negative number raised to a fractional power ({a}^{b})")
    return r


def index(xs, i: int):
    try:
        return xs[i]
    except IndexError:
        raise EvalError(f"index {number(i)} is out of range for a list of {len(xs)}") from None


def head(xs):
    return Just(xs[0]) if xs else None


def last(xs):
    return Just(xs[-1]) if xs else None


def with_default(d, m):
    return d if m is None else m.value


def show(v: Any) -> str:
    """A value as Scarab writes it; an Int too long to write (over 4,300 digits) as ``about 10^N``."""
    if isinstance(v, bool):
        return "True" if v else "False"
    if v is None:
        return "Nothing"
    if isinstance(v, Just):
        return f"Just({show(v.value)})"
    if isinstance(v, tuple):
        return "(" + ", ".join(show(x) for x in v) + ")"
    if isinstance(v, list):
        return "[" + ", ".join(show(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {show(x)}" for k, x in v.items()) + "}"
    try:
        return str(v)
    except ValueError:  # Python writes Ints of up to 4,300 digits (sys.set_int_max_str_digits)
        return number(v)


def show_value(v: Any) -> str:
    """``show(v)``: the text of a value, within ``limits.ITEMS`` characters."""
    return items(show(v))


def fold(f, init, xs):
    charge(len(xs))
    acc = init
    for x in xs:
        acc = f(acc, x)
    return acc


def sign(x):
    return (x > 0) - (x < 0) if isinstance(x, int) else float((x > 0) - (x < 0))
