"""The simulator as a scheduled source: physics advances on the engine's own clock.

One ``SimSource`` per robot the spec drives; all of them share one ``Simulation``.  A
source's ``next_due()`` is its robot's next sensor refresh; ``fire(now)`` steps the shared
physics up to ``now`` (a no-op when another robot's source already did) and returns the
refresh's events.  Nothing here reads a wall clock, so a run on a ``VirtualClock`` is
exact, repeatable bit for bit, and as fast as the CPU allows.
"""
from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

from scarab.runtime.source import Bus, Event, Source

from ..robots import OutputError
from .errors import WorldError
from .physics import RobotTruth, SimRobot, Simulation
from .rays import RobotSensors
from .world import MODEL, World

#: input name -> Scarab type, in the order one refresh emits them
INPUT_TYPES = MODEL.input_types
_WHEELS = MODEL.input("wheels").fields
_STATUS = MODEL.input("status").fields
_LINK_UP = dict(zip(MODEL.input("link").fields, (True, 0.0, 0)))


def motion_status(robot: SimRobot) -> dict[str, int]:
    """The ``K`` status: wheels reach their speed at once, so always on target, error 0."""
    mode = 1 if robot.speed_mode else 0
    return dict(zip(_STATUS, (0, mode, 0) * 2))


class _Bound:
    """One robot as the spec sees it: its prefix, sensors and refresh schedule."""

    def __init__(self, sim: Simulation, robot: SimRobot, qualifier: str | None) -> None:
        self.robot, self.qualifier = robot, qualifier
        self.prefix = f"{qualifier}." if qualifier else ""
        self.sensors = RobotSensors(sim, robot)
        self.period = round(robot.cfg.sensor_period_ms / 1000.0 * sim.rate)
        self.next_tick = 0
        self.wanted: list[str] = []
        self.link_sent = False
        self.trajectory: list[tuple[float, float, float, float]] = []


class SimSource(Source):
    """The simulated robots a spec drives, as one lockstep source (see the module docstring).

    One source for all robots keeps the engine's per-event work independent of how many
    robots there are (it asks every source for its next time and hands every source
    every output).

    Args:
        sim: the simulation.
        bindings: (world robot, the spec's name for it or None for the default robot).
        record: keep ``(t, x, y, heading)`` at every refresh (``trajectories``).
    """

    realtime = False
    #: called with no arguments after every refresh (a recording samples the ground truth there)
    on_refresh: Callable[[], None] | None = None

    def __init__(self, sim: Simulation, bindings: Sequence[tuple[SimRobot, str | None]],
                 record: bool = False) -> None:
        self.sim = sim
        self.bound = [_Bound(sim, r, q) for r, q in bindings]
        self.record = record
        self.name = "sim"
        self._outputs = {}
        for b in self.bound:
            self._outputs[b.prefix + "motors"] = (b, "motors")
            self._outputs[b.prefix + "leds"] = (b, "leds")
        self._bus: Bus | None = None
        self._next_tick = 0

    @property
    def robots(self) -> list[SimRobot]:
        """The driven robots, in the order of ``robot_names``."""
        return [b.robot for b in self.bound]

    @property
    def robot(self) -> SimRobot:
        """The first (usually the only) driven robot."""
        return self.bound[0].robot

    @property
    def sensors(self) -> RobotSensors:
        return self.bound[0].sensors

    @property
    def trajectories(self) -> dict[str | None, list[tuple[float, float, float, float]]]:
        """Per spec robot name: ``(t, x, y, heading)`` at every refresh (when recording)."""
        return {b.qualifier: b.trajectory for b in self.bound}

    @property
    def trajectory(self) -> list[tuple[float, float, float, float]]:
        return self.bound[0].trajectory

    def provides(self) -> Mapping[str, str]:
        return {b.prefix + k: v for b in self.bound for k, v in INPUT_TYPES.items()}

    def open(self, bus: Bus, wanted: frozenset[str]) -> None:
        self._bus = bus
        self.want(wanted)
        for b in self.bound:
            # first refresh on the step grid at or after the simulation's present
            b.next_tick = -(-self.sim.tick // b.period) * b.period
        self._next_tick = min(b.next_tick for b in self.bound)

    def want(self, wanted: frozenset[str]) -> bool:
        """A swap of plans: read what the new plan reads, from the next refresh on."""
        for b in self.bound:
            b.wanted = [k for k in INPUT_TYPES if b.prefix + k in wanted]
        return True

    def next_due(self) -> float | None:
        return self._next_tick / self.sim.rate

    def fire(self, now: float) -> list[Event]:
        self.sim.advance(now)
        tick = self._next_tick
        events: list[Event] = []
        for b in self.bound:
            if b.next_tick == tick:
                b.next_tick += b.period
                self._refresh(b, events)
        self._next_tick = min(b.next_tick for b in self.bound)
        if self.on_refresh is not None:
            self.on_refresh()
        return events

    def _refresh(self, b: _Bound, events: list[Event]) -> None:
        r, p = b.robot, b.prefix
        if self.record:
            b.trajectory.append((self.sim.t, *r.pose()))
        for key in b.wanted:
            if key == "infrared":
                events.append((p + key, b.sensors.infrared()))
            elif key == "light":
                events.append((p + key, b.sensors.light()))
            elif key == "wheels":
                events.append((p + key, dict(zip(_WHEELS, r.encoders()))))
            elif key == "wheels_mm":
                mm = r.cfg.mm_per_pulse
                events.append((p + key, {w: n * mm for w, n in zip(_WHEELS, r.encoders())}))
            elif key == "speed":
                events.append((p + key, dict(zip(_WHEELS, (r.left, r.right)))))
            elif key == "status":
                events.append((p + key, motion_status(r)))
            elif key == "link" and not b.link_sent:
                b.link_sent = True
                events.append((p + key, dict(_LINK_UP)))

    def deliver(self, now: float, outputs: Mapping[str, Any]) -> None:
        mine = [(self._outputs[k], v) for k, v in outputs.items() if k in self._outputs]
        if not mine:
            return
        self.sim.advance(now)  # a timer output between refreshes takes effect from here
        for (b, kind), value in mine:
            robot = b.robot
            try:
                if kind == "motors":
                    robot.drive(*MODEL.motors(value, robot.cfg.max_speed))
                else:
                    robot.leds = list(MODEL.led_states(value))
            except OutputError as exc:  # the driver's check and words, so both agree
                if kind == "motors":  # a fault like any other: the robot must not drive on
                    robot.set_speeds(0, 0)
                if self._bus is not None:
                    what = "stopped the motors:" if kind == "motors" else "ignored"
                    self._bus.warn(self.name, f"{what} {b.prefix}{kind} value {value!r}: {exc}")

    def fault(self, now: float, message: str) -> None:
        self.sim.advance(now)
        for b in self.bound:
            b.robot.set_speeds(0, 0)

    def close(self, reason: str) -> None:
        # the run may end between refreshes: bring the world up to the end of the run
        if self._bus is not None:
            self.sim.advance(self._bus.clock.now())
        for b in self.bound:
            b.robot.set_speeds(0, 0)


def assign_robots(world: World, names: Sequence[str | None]) -> list[int]:
    """Which world robot each spec robot drives: same name first, then the rest in file order.

    Raises:
        WorldError: when the world has fewer robots than the spec drives.
        ValueError: when a name is given twice.
    """
    if len(set(names)) != len(names):
        raise ValueError(f"robot names must be unique: {list(names)}")
    by_name = {r.name: i for i, r in enumerate(world.robots) if r.name}
    result: list[int | None] = [by_name.get(n) if n is not None else None for n in names]
    free = [i for i in range(len(world.robots)) if i not in result]
    for k, idx in enumerate(result):
        if idx is None:
            if not free:
                raise world.error(("robots",), f"the spec drives {len(names)} robots but world "
                                  f"'{world.name}' has {len(world.robots)}")
            result[k] = free.pop(0)
    return [int(i) for i in result]  # type: ignore[arg-type]


def make_sim_sources(world: World, robot_names: Sequence[str | None] = (None,),
                     seed: int | None = None, record: bool = False) -> list[SimSource]:
    """The lockstep source for the robots a spec drives, on one new ``Simulation``.

    Args:
        world: a world from :func:`scarab.sim.load_world` (or built in Python).
        robot_names: the spec's robot names, None for the unnamed default robot.
        seed: noise seed; None uses the world's ``seed``.
        record: keep each robot's trajectory (``source.trajectories``).

    Returns:
        A list with one source serving every name, in the given order; ``.sim`` is the
        simulation (``.truth()``, ``.summary()``), see also :func:`sim_summary`.
    """
    sim = Simulation(world, seed)
    picks = assign_robots(world, list(robot_names))
    return [SimSource(sim, [(sim.robots[i], n) for n, i in zip(robot_names, picks)], record)]


def sim_summary(sources: Sequence[Source]) -> str | None:
    """The ground-truth summary of the simulation behind these sources (None if none is)."""
    for s in sources:
        if isinstance(s, SimSource):
            return s.sim.summary()
    return None


def sim_truth(sources: Sequence[Source]) -> list[RobotTruth]:
    """Ground truth of every robot in the simulation behind these sources."""
    for s in sources:
        if isinstance(s, SimSource):
            return s.sim.truth()
    return []


__all__ = ["INPUT_TYPES", "SimSource", "WorldError", "assign_robots", "make_sim_sources",
           "motion_status", "sim_summary", "sim_truth"]
