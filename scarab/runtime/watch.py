"""Watch chosen signals of a running program: each new value, with its time.

``Watched(program, names, report)`` is a program for the engine (the same interface as
``Program``) that runs the real one and, after every event, calls ``report(t, name,
value)`` for each watched signal whose value changed.  The start tick reports every
watched signal once, so a reader knows all of them from t = 0.  Nothing is added to
the plan: replaying a log with or without watching gives the same outputs.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, Sequence

Report = Callable[[float, str, Any], None]

#: Signals other tools find by name (docs/logs.md), at the root or under a module alias.
KNOWN_SIGNALS = ("position", "wheels_mm_diff", "obstacle_distances", "current_obstacles",
                 "obstacles", "path", "target")


def signal_names(plan: dict) -> list[str]:
    """The plan's signals that can be watched: every node but inputs and outputs, in plan order."""
    return [n["name"] for n in plan["nodes"] if n["kind"] not in ("input", "output")]


def find_signal(plan: dict, name: str) -> str | None:
    """The plan's signal called ``name`` at the root, else under a module alias (``odo.name``)."""
    names = signal_names(plan)
    if name in names:
        return name
    return next((n for n in names if n.endswith("." + name)), None)


def accumulates(plan: dict, name: str) -> bool:
    """Whether signal ``name`` is a ``Points`` value: every point so far, longer at each change.

    A log that wrote it at each change would grow as the square of the run (an explorer's
    5 minutes: 600 MB); its replay computes it again from the inputs instead.
    """
    return any(n["name"] == name and n.get("type") == "Points" for n in plan["nodes"])


def known_signals(plan: dict) -> list[str]:
    """The well-known signals (``KNOWN_SIGNALS``) this plan has, by their names in the plan,
    but not those that accumulate (``accumulates``): a log's default signals."""
    found = (find_signal(plan, k) for k in KNOWN_SIGNALS)
    return [n for n in found if n is not None and not accumulates(plan, n)]


class Watched:
    """A program that reports the new values of some of its signals (see the module docstring).

    Args:
        program: a ``Program``.
        names: signal names of the plan (``signal_names``).
        report: called as ``report(t, name, value)``; values are the program's own: never mutate.
    """

    def __init__(self, program, names: Iterable[str], report: Report) -> None:
        self.program = program
        self.inputs = program.inputs
        self.has_timers = getattr(program, "has_timers", True)
        self._report = report
        index = {n: i for i, n in enumerate(program.names)}
        self._watch = [(n, index[n]) for n in names]
        self._last: list[Any] = [None] * len(self._watch)

    def _check(self, now: float) -> None:
        V, last, report = self.program.V, self._last, self._report
        for k, (name, i) in enumerate(self._watch):
            v = V[i]
            old = last[k]
            if v is not old and v != old:
                last[k] = v
                report(now, name, v)

    def start(self, now: float) -> Sequence:
        out = self.program.start(now)
        V = self.program.V
        for k, (name, i) in enumerate(self._watch):
            self._last[k] = V[i]
            self._report(now, name, V[i])
        return out

    def push(self, name: str, value: Any, now: float) -> Sequence:
        out = self.program.push(name, value, now)
        self._check(now)
        return out

    def handler(self, name: str) -> Callable[[Any, float], Sequence]:
        run, check = self.program.handler(name), self._check

        def event(value: Any, now: float) -> Sequence:
            out = run(value, now)
            check(now)
            return out
        return event

    def next_due(self) -> float | None:
        return self.program.next_due()

    def fire_due(self, now: float) -> Sequence:
        out = self.program.fire_due(now)
        self._check(now)
        return out

    # ---- a swap of plans (Engine.swap): the new program is watched too -----------------
    @property
    def plan(self) -> dict:
        return self.program.plan

    @property
    def swap(self):
        return self.program.swap

    @property
    def names(self) -> list[str]:
        return self.program.names

    @property
    def V(self) -> list:
        return self.program.V

    def successor(self, plan: dict) -> "Watched":
        """The new program, watching the same signals where the new plan still has them."""
        new = self.program.successor(plan)
        return Watched(new, [n for n, _ in self._watch if n in new.names], self._report)

    def take_over(self, old: "Watched", now: float) -> Sequence:
        out = self.program.take_over(old.program, now)
        last = {name: v for (name, _), v in zip(old._watch, old._last)}
        self._last = [last.get(name) for name, _ in self._watch]
        self._check(now)  # what the swap changed: a signal that started again, one recomputed
        return out


__all__ = ["KNOWN_SIGNALS", "Watched", "accumulates", "find_signal", "known_signals", "signal_names"]
