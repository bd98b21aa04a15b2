"""The assertions of a scenario, as monitors of one run: each decides pass or fail with a figure.

``expect.build_checks`` makes them from a scenario's ``expect`` list, fresh for each run.
During the run a monitor sees the signals it watches change (``on_signal``) and, when
it asks, every sensor refresh (``on_refresh``); ``finish`` gives its :class:`Outcome`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from ..runtime.values import Just, to_json
from .format import Bounds, Instant
from .walls import mapped_share, to_world, wall_gaps


@dataclass
class Outcome:
    """One assertion's verdict: the figure that decided it, in words and as a number."""

    key: str
    passed: bool
    figure: float | int | None
    text: str
    #: named figures for tables (``reach_time``...), JSON-able
    figures: dict[str, Any] = field(default_factory=dict)
    #: not written in the scenario (``runtime_errors: {max: 0}`` by default)
    implicit: bool = False


@dataclass
class RunView:
    """What monitors may look at: the simulation (None without a world), the driven robots, the faults."""

    sim: Any
    robots: list
    starts: list[tuple[float, float, float]]
    world: Any
    faults: list
    t_end: float = 0.0


def _num(x: float) -> str:
    return f"{x:.3g}" if abs(x) < 100 else f"{x:.0f}"


def _mm(x: float) -> str:
    return f"{x / 1000:.2f} m" if abs(x) >= 1000 else f"{x:.1f} mm"


def _range(b: Bounds, unit: Callable[[float], str] = _num) -> str:
    if b.min is not None and b.max is not None:
        return f"{unit(b.min)} to {unit(b.max)}"
    return f"at least {unit(b.min)}" if b.min is not None else f"at most {unit(b.max)}"


def _show(v: Any) -> str:
    return "nothing" if v is None else (v if isinstance(v, str) else repr(v).replace("'", ""))


class Check:
    """A monitor; subclasses set ``signals`` and ``refresh`` to say what they watch."""

    signals: tuple[str, ...] = ()
    refresh = False

    def __init__(self, key: str, robot: int) -> None:
        self.key, self.robot = key, robot

    def on_signal(self, t: float, name: str, value: Any, view: RunView) -> None:
        pass

    def on_refresh(self, view: RunView) -> None:
        pass

    def finish(self, view: RunView) -> Outcome:
        raise NotImplementedError

    def figure_keys(self) -> tuple[str, ...]:
        """The names this check adds to a result's figures (``Outcome.figures``), known before the run."""
        return ()


# ---- the ground truth --------------------------------------------------------------

TRUTH = {  # kind -> (RobotTruth field, words, unit)
    "contacts": ("contacts", "contacts", lambda x: f"{x:g}"),
    "contact_time": ("contact_time", "time in contact", lambda x: f"{x:.2f} s"),
    "distance": ("distance_mm", "distance", _mm),
}


class TruthBounds(Check):
    """contacts, contact_time, distance: the simulator's count at the end, within bounds."""

    def __init__(self, key: str, robot: int, kind: str, bounds: Bounds) -> None:
        super().__init__(key, robot)
        self.kind, self.bounds = kind, bounds

    def finish(self, view: RunView) -> Outcome:
        attr, words, unit = TRUTH[self.kind]
        x = getattr(view.sim.truth()[view.robots[self.robot].index], attr)
        return Outcome(self.key, self.bounds.holds(x), x, f"{words} {unit(x)} ({_range(self.bounds, unit)})")


class RuntimeErrors(Check):
    """How many times an expression failed; the first failure is quoted."""

    def __init__(self, key: str, bounds: Bounds, implicit: bool = False) -> None:
        super().__init__(key, 0)
        self.bounds, self.implicit = bounds, implicit

    def finish(self, view: RunView) -> Outcome:
        n = len(view.faults)
        text = f"runtime errors {n} ({_range(self.bounds)})"
        if n and not self.bounds.holds(n):
            f = view.faults[0]
            text += f": first {f.location}: in '{f.node}' at t={f.t:.3f}s: {f.message}"
        return Outcome(self.key, self.bounds.holds(n), n, text, {}, self.implicit)


def _place(point, frame: str, start: tuple[float, float, float]) -> tuple[float, float]:
    return to_world([point], start)[0] if frame == "map" else (float(point[0]), float(point[1]))


class Reach(Check):
    """The robot comes within ``within`` mm of a point by a time: the closest approach, and when."""

    refresh = True

    def __init__(self, key: str, robot: int, body) -> None:
        super().__init__(key, robot)
        self.body = body
        self.best, self.best_t, self.first_t = math.inf, None, None
        self.target: tuple[float, float] | None = None

    def on_refresh(self, view: RunView) -> None:
        sim = view.sim
        if self.body.by is not None and sim.t > self.body.by + 1e-9:
            return
        if self.target is None:
            self.target = _place(self.body.point, self.body.frame, view.starts[self.robot])
        x, y, _ = view.robots[self.robot].pose()
        d = math.hypot(x - self.target[0], y - self.target[1])
        if d < self.best:
            self.best, self.best_t = d, sim.t
        if self.first_t is None and d <= self.body.within:
            self.first_t = sim.t

    def figure_keys(self) -> tuple[str, ...]:
        return f"{self.key}_mm", f"{self.key}_time"

    def finish(self, view: RunView) -> Outcome:
        b = self.body
        where = f"({_num(b.point[0])}, {_num(b.point[1])}){' on the map' if b.frame == 'map' else ''}"
        by = f" by {b.by:g} s" if b.by is not None else ""
        figures = {f"{self.key}_mm": self.best if self.best_t is not None else None, f"{self.key}_time": self.first_t}
        if self.first_t is not None:
            return Outcome(self.key, True, self.first_t,
                           f"reached {where} at t={self.first_t:.1f} s (within {_num(b.within)} mm{by})", figures)
        closest = f"{_mm(self.best)} at t={self.best_t:.1f} s" if self.best_t is not None else "never sampled"
        return Outcome(self.key, False, self.best if self.best_t is not None else None,
                       f"did not reach {where}: closest {closest} (within {_num(b.within)} mm{by})", figures)


def project(value: Any, path: tuple) -> Any:
    """A field of a value, along ``path`` (names and indices); Just is looked through, Nothing stays."""
    for part in path:
        if isinstance(value, Just):
            value = value.value
        if value is None:
            return None
        try:
            value = value[part]
        except (IndexError, KeyError, TypeError):
            return None
    return value


def _matches(v: Any, want: Any) -> bool:
    """``v`` (JSON) is the wanted value, or a number in the wanted range."""
    if isinstance(want, Bounds):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and want.holds(v)
    return v == want


class Moment:
    """Counts the times a watched value becomes the wanted one (or enters the wanted range).

    The value at the start is where it starts from, not a change: it never counts.
    """

    def __init__(self, name: str, path: tuple, when: Instant, want: Any) -> None:
        self.name, self.path, self.when, self.want = name, path, when, want
        self.was: bool | None = None
        self.seen = 0

    def step(self, value: Any) -> bool:
        """True at the change that is the moment."""
        now = _matches(to_json(project(value, self.path)), self.want)
        became, self.was = now and self.was is False, now
        if became:
            self.seen += 1
            return self.seen == self.when.count
        return False

    def words(self) -> str:
        nth = {1: "1st", 2: "2nd", 3: "3rd"}.get(self.when.count, f"{self.when.count}th")
        want = _range(self.want) if isinstance(self.want, Bounds) else _show(self.want)
        return f"the {nth} time {label(self.name, self.path)} became {want}"


def label(name: str, path: tuple) -> str:
    return name + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path)


class Near(Check):
    """The robot is within ``within`` mm of a point (its start by default) at a time, a signal's change or the end."""

    def __init__(self, key: str, robot: int, body, moment: Moment | None) -> None:
        super().__init__(key, robot)
        self.body, self.moment = body, moment
        self.signals = (moment.name,) if moment else ()
        self.refresh = body.at is not None
        self.pose: tuple[float, float, float] | None = None

    def on_signal(self, t: float, name: str, value: Any, view: RunView) -> None:
        if self.pose is None and self.moment.step(value):
            self.pose = (t, *view.robots[self.robot].pose()[:2])

    def on_refresh(self, view: RunView) -> None:
        if self.pose is None and view.sim.t >= self.body.at - 1e-9:
            self.pose = (view.sim.t, *view.robots[self.robot].pose()[:2])
            self.refresh = False

    def figure_keys(self) -> tuple[str, ...]:
        return (self.key,)

    def finish(self, view: RunView) -> Outcome:
        b, start = self.body, view.starts[self.robot]
        target = start[:2] if b.point is None else _place(b.point, b.frame, start)
        what = "the start" if b.point is None else f"({_num(b.point[0])}, {_num(b.point[1])})"
        if self.moment is None and b.at is None:
            x, y, _ = view.robots[self.robot].pose()
            self.pose, when = (view.t_end, x, y), f"at the end (t={view.t_end:.1f} s)"
        elif self.pose is None:
            why = (f"{self.moment.words()}: it did {self.moment.seen} of {self.moment.when.count} times"
                   if self.moment else f"t={b.at:g} s")
            return Outcome(self.key, False, None, f"never came: {why} by the end (t={view.t_end:.1f} s)",
                           {self.key: None})
        else:
            when = f"at {self.moment.words()} (t={self.pose[0]:.1f} s)" if self.moment else f"at t={self.pose[0]:.1f} s"
        d = math.hypot(self.pose[1] - target[0], self.pose[2] - target[1])
        return Outcome(self.key, d <= b.within, d, f"{_mm(d)} from {what} {when} (within {_num(b.within)} mm)",
                       {self.key: d})


# ---- signals ---------------------------------------------------------------------------

class SignalTest(Check):
    """final, ever, always, never (a value or a range) or changes (a count range) of a signal's values."""

    def __init__(self, key: str, name: str, path: tuple, test: str, want: Any) -> None:
        super().__init__(key, 0)
        self.signals = (name,)
        self.name, self.path, self.test, self.want = name, path, test, want
        self.last: Any = None
        self.started = False
        self.changes = 0
        self.hit: tuple[float, Any] | None = None  # the first value that decides ever/always/never
        self.lo = self.hi = None

    def matches(self, v: Any) -> bool:
        return _matches(v, self.want)

    def on_signal(self, t: float, name: str, value: Any, view: RunView) -> None:
        v = to_json(project(value, self.path))
        if self.started and v == self.last:
            return
        if self.started:
            self.changes += 1
        self.started, self.last = True, v
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            self.lo = v if self.lo is None else min(self.lo, v)
            self.hi = v if self.hi is None else max(self.hi, v)
        if self.hit is None and self.test in ("ever", "always", "never"):
            if self.matches(v) == (self.test != "always"):
                self.hit = (t, v)

    def figure_keys(self) -> tuple[str, ...]:
        return (self.key,)

    def finish(self, view: RunView) -> Outcome:
        what, want, test = label(self.name, self.path), self.want, self.test
        wanted = _range(want) if isinstance(want, Bounds) else _show(want)
        seen = f" (values {_num(self.lo)} to {_num(self.hi)})" if self.lo is not None else ""
        if test == "changes":
            ok = want.holds(self.changes)
            times = "1 time" if self.changes == 1 else f"{self.changes} times"
            return Outcome(self.key, ok, self.changes, f"{what} changed {times} ({wanted})",
                           {self.key: self.changes})
        if test == "final":
            v = self.last
            figure = v if isinstance(v, (int, float)) and not isinstance(v, bool) else None
            return Outcome(self.key, self.matches(v), figure, f"{what} ended {_show(v)} (wanted {wanted})",
                           {self.key: v})
        if test == "ever":
            ok = self.hit is not None
            text = (f"{what} was {_show(self.hit[1])} at t={self.hit[0]:.2f} s" if ok
                    else f"{what} was never {wanted}{seen}")
        elif test == "always":
            ok = self.hit is None
            text = (f"{what} was always {wanted}{seen}" if ok
                    else f"{what} was {_show(self.hit[1])} at t={self.hit[0]:.2f} s (wanted always {wanted})")
        else:
            ok = self.hit is None
            text = (f"{what} was never {wanted}{seen}" if ok
                    else f"{what} was {_show(self.hit[1])} at t={self.hit[0]:.2f} s (wanted never {wanted})")
        return Outcome(self.key, ok, None, text, {self.key: ok})


class WallsMapped(Check):
    """The share of wall length that the final ``obstacles`` value covers (``walls.py`` defines it)."""

    def __init__(self, key: str, robot: int, name: str, body) -> None:
        super().__init__(key, robot)
        self.signals = (name,)
        self.name, self.body = name, body
        self.value: Any = ()

    def on_signal(self, t: float, name: str, value: Any, view: RunView) -> None:
        self.value = value

    def figure_keys(self) -> tuple[str, ...]:
        return (self.key,)

    def finish(self, view: RunView) -> Outcome:
        b = self.body
        points = to_world(list(self.value), view.starts[self.robot])
        share, mapped, pieces = mapped_share(view.world, points, b.within, b.spacing)
        return Outcome(self.key, share >= b.min, share,
                       f"walls mapped {share:.1%} ({mapped} of {pieces} pieces of {_num(b.spacing)} mm, "
                       f"{len(points)} points within {_num(b.within)} mm; at least {b.min:.0%})",
                       {self.key: share})


class WallGaps(WallsMapped):
    """The holes in the final ``obstacles`` value along the walls it mapped (``walls.py`` defines them)."""

    def figure_keys(self) -> tuple[str, ...]:
        return (self.key, self.key + "_mm")

    def finish(self, view: RunView) -> Outcome:
        b = self.body
        gaps = wall_gaps(view.world, to_world(list(self.value), view.starts[self.robot]), b.within, b.spacing,
                         b.min_length)
        return Outcome(self.key, len(gaps) <= b.max, len(gaps),
                       f"wall gaps {len(gaps)} ({_num(sum(gaps))} mm unmapped between mapped pieces, gaps of "
                       f"{_num(b.min_length)} mm or more; at most {b.max})",
                       {self.key: len(gaps), self.key + "_mm": sum(gaps)})


__all__ = ["Check", "Moment", "Near", "Outcome", "Reach", "RunView", "RuntimeErrors", "SignalTest", "TRUTH",
           "TruthBounds", "WallGaps", "WallsMapped", "label", "project"]
