"""A scenario's assertions made into monitors for one run, checked against the plan.

Everything that needs the plan is checked here: the robot an assertion names, the
signals and fields it reads, the types of the values it compares.  A mistake is
reported through ``locate(loc, message)``, which places it in the scenario file.
"""
from __future__ import annotations

from typing import Any, Callable, Sequence

from ..compiler.diagnostics import did_you_mean
from ..runtime.typecheck import EventsError, check_value, parse
from ..runtime.values import to_json
from ..runtime.watch import find_signal, signal_names
from .checks import (TRUTH, Check, Moment, Near, Reach, RuntimeErrors, SignalTest, TruthBounds, WallGaps, WallsMapped,
                     label)
from .format import Bounds, Expect

#: ``locate(loc, message)`` returns the error to raise, placed at ``loc`` in the scenario
Locate = Callable[[tuple, str], Exception]

_NUMBERS = (("Int",), ("Float",))


_PLAIN = {"Int", "Float", "Bool", "String", "Tag"}


def _opaque(t: tuple) -> str | None:
    """The first library type (``Points``, ``Mesh``) inside ``t``: its values are not compared as data."""
    if t[0] in ("List", "Maybe"):
        return _opaque(t[1])
    if t[0] in ("tuple", "record"):
        parts = t[1] if t[0] == "tuple" else [s for _, s in t[1]]
        return next((o for o in map(_opaque, parts) if o), None)
    return None if t[0] in _PLAIN or t[0][:1].islower() else t[0]


def _walk(type_text: str, path: tuple, at: tuple, locate: Locate) -> tuple:
    """The type of a field of a signal of type ``type_text``, or the error at ``at``."""
    t = parse(type_text)
    for part in path:
        while t[0] == "Maybe":
            t = t[1]
        if t[0] == "record" and isinstance(part, str):
            names = dict(t[1])
            if part not in names:
                raise locate(at, f"no field '{part}' in a value of type {type_text} (its fields: {', '.join(names)})")
            t = names[part]
        elif t[0] == "tuple" and isinstance(part, int) and 0 <= part < len(t[1]):
            t = t[1][part]
        elif t[0] == "List" and isinstance(part, int):
            t = t[1]
        else:
            raise locate(at, f"field {part!r} does not fit a value of type {type_text}")
    return t


def _type_text(t: tuple) -> str:
    if t[0] in ("List", "Maybe"):
        return f"{t[0]} {_type_text(t[1])}"
    if t[0] == "tuple":
        return "(" + ", ".join(_type_text(s) for s in t[1]) + ")"
    if t[0] == "record":
        return "{" + ", ".join(f"{n}: {_type_text(s)}" for n, s in t[1]) + "}"
    return t[0]


def _expected(value: Any, t: tuple, at: tuple, what: str, locate: Locate) -> Any:
    """A wanted value as JSON (to compare with ``to_json`` of the signal), or a range for a number."""
    if t in _NUMBERS and isinstance(value, dict):
        try:
            return Bounds.model_validate(value)
        except Exception:
            raise locate(at, f"a range for {what} is {{min: a, max: b}}") from None
    try:
        return to_json(check_value(value, _type_text(t), what))
    except EventsError as exc:
        raise locate(at, str(exc)) from None


def _signal(plan: dict, name: str, at: tuple, locate: Locate) -> tuple[str, str]:
    """The plan's name and type of a signal named in a scenario."""
    found = find_signal(plan, name)
    if found is None:
        hint = did_you_mean(name, signal_names(plan))
        raise locate(at, f"the plan has no signal '{name}'" + (f": {hint}" if hint else
                     f" (its signals: {', '.join(signal_names(plan)) or 'none'})"))
    return found, next(n["type"] for n in plan["nodes"] if n["name"] == found)


def _path(f) -> tuple:
    if f is None:
        return ()
    return tuple(f) if isinstance(f, list) else (f,)


def _key(e: Expect) -> str:
    """The name of an assertion's figures: its kind, or the signal and its test (``leg.mode.final``)."""
    if e.kind == "signal":
        return f"{label(e.signal.name, _path(e.signal.field))}.{e.signal.test}"
    return e.kind + (f".{e.robot}" if e.robot else "")


def robot_names(plan: dict) -> list[str | None]:
    """The spec's robot names in the plan's order (None for the unnamed one)."""
    return [None if r == "" else r for r in plan.get("robots", [])] or [None]


def build_checks(expect: Sequence[Expect], plan: dict, has_world: bool, locate: Locate) -> list[Check]:
    """Fresh monitors for one run, in the scenario's order, and ``runtime_errors: {max: 0}`` when not given.

    Raises:
        what ``locate`` makes: a robot, signal or field the plan does not have, a value of the wrong type.
    """
    names = robot_names(plan)
    keys = [_key(e) for e in expect]
    checks: list[Check] = []
    for i, e in enumerate(expect):
        kind, body, at = e.kind, e.body, ("expect", i)
        key = keys[i] if keys.count(keys[i]) == 1 else f"{keys[i]}[{i}]"
        if e.robot is not None and e.robot not in names:
            named = ", ".join(n for n in names if n) or "one unnamed robot"
            raise locate(at + ("robot",), f"the spec has no robot '{e.robot}' (it drives {named})")
        robot = names.index(e.robot) if e.robot is not None else 0
        if kind not in ("signal", "runtime_errors") and not has_world:
            raise locate(at + (kind,), f"'{kind}' needs the simulator's ground truth: give the scenario a world")
        if kind in TRUTH:
            checks.append(TruthBounds(key, robot, kind, body))
        elif kind == "runtime_errors":
            checks.append(RuntimeErrors(key, body))
        elif kind == "reach":
            checks.append(Reach(key, robot, body))
        elif kind == "near":
            moment = None
            if body.when is not None:
                w_at = at + ("near", "when")
                name, type_text = _signal(plan, body.when.signal, w_at + ("signal",), locate)
                t = _walk(type_text, _path(body.when.field), w_at + ("field",), locate)
                if _opaque(t):
                    raise locate(w_at + ("signal",), f"'{body.when.signal}' holds a {_opaque(t)}, which cannot be compared")
                want = _expected(body.when.becomes, t, w_at + ("becomes",), f"{body.when.signal}", locate)
                moment = Moment(name, _path(body.when.field), body.when, want)
            checks.append(Near(key, robot, body, moment))
        elif kind == "signal":
            s_at = at + ("signal",)
            name, type_text = _signal(plan, body.name, s_at + ("name",), locate)
            path = _path(body.field)
            t = _walk(type_text, path, s_at + ("field",), locate)
            if _opaque(t):
                raise locate(s_at + ("name",), f"'{label(body.name, path)}' holds a {_opaque(t)}, which a signal "
                             "check cannot compare: check a signal made from it (points_count, say)")
            test = body.test
            if test == "changes":
                want = body.changes
            else:
                want = _expected(getattr(body, test), t, s_at + (test,), label(body.name, path), locate)
            checks.append(SignalTest(key, name, path, test, want))
        else:  # walls_mapped, wall_gaps
            w_at = at + (kind,)
            name, type_text = _signal(plan, body.signal, w_at + ("signal",) if "signal" in body.model_fields_set
                                      else w_at, locate)
            t = parse(type_text)
            if t != ("Points",) and t != ("List", ("tuple", (("Float",), ("Float",)))):
                raise locate(w_at, f"{kind} reads obstacle points: '{name}' is a {type_text}, "
                                   "not a List (Float, Float) or Points")
            checks.append((WallsMapped if kind == "walls_mapped" else WallGaps)(key, robot, name, body))
    if not any(e.kind == "runtime_errors" for e in expect):
        checks.append(RuntimeErrors("runtime_errors", Bounds(max=0), implicit=True))
    return checks


__all__ = ["Locate", "build_checks", "robot_names"]
