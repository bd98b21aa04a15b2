"""Run one case in lockstep on a virtual clock and judge it: the same case gives the same result.

``run_case(case)`` builds the program and the simulated world afresh, runs the case's
duration, and returns a :class:`Result`: pass or fail, each assertion's outcome, and the
run's figures (the ground truth of every driven robot, runtime errors, and each
assertion's figures).  Nothing but the wall time depends on the machine or the moment,
so a sweep may run cases in any process and in any order.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

from ..runtime.clock import VirtualClock
from ..runtime.engine import Engine
from ..runtime.executor import executor_for
from ..runtime.program import Program
from ..runtime.record import ScriptedSource, make_header, open_recorder
from ..runtime.watch import Watched, accumulates, known_signals
from ..sim import make_sim_sources
from ..sim.truth import SimTruth, log_world
from .case import Case
from .checks import Check, Outcome, RunView
from .expect import build_checks, robot_names
from .format import ScenarioError


@dataclass
class Result:
    """One run's verdict and figures.

    ``figures`` maps names to numbers (or None, or a signal's final value): per driven
    robot ``distance_mm``, ``contacts``, ``contact_time``, ``x``, ``y`` (mm) and
    ``heading`` (degrees) at the end, prefixed ``NAME.`` when the spec drives several;
    ``runtime_errors``, ``t_end``, ``seed``; and each assertion's own (``reach_time``,
    ``walls_mapped``...).  Everything but ``wall_s`` is the same on every run of the case.
    """

    name: str
    passed: bool
    outcomes: list[Outcome]
    figures: dict[str, Any]
    t_sim: float
    wall_s: float
    reason: str = ""
    warnings: list[str] = field(default_factory=list)

    @property
    def decided(self) -> list[Outcome]:
        """The outcomes that decided: the failed ones when it failed, else all."""
        failed = [o for o in self.outcomes if not o.passed]
        return failed or [o for o in self.outcomes if not o.implicit] or self.outcomes

    def summary(self, label: str | None = None) -> str:
        """``PASS name: figures [simulated, seed, wall]``, the line ``scarab test`` prints (``label``: the name)."""
        verdict = "PASS" if self.passed else "FAIL"
        seed = f", seed {self.figures['seed']}," if self.figures.get("seed") is not None else ""
        return (f"{verdict} {label or self.name}: {'; '.join(o.text for o in self.decided)} "
                f"[{self.t_sim:g} s simulated{seed} in {self.wall_s:.2f} s]")


def _refresh_hook(checks: list[Check], view: RunView, recorder):
    """What the simulator calls after each sensor refresh: the checks that ask for it, then the log."""
    watching = [c for c in checks if c.refresh]

    def on_refresh() -> None:
        for c in watching:
            if c.refresh:
                c.on_refresh(view)
        if recorder is not None:
            recorder.sample_truth()
    return on_refresh if watching or recorder is not None else None


def _report(checks: list[Check], view: RunView, recorder, recorded: list[str]):
    """What ``Watched`` calls with each new value: the checks watching it, then the log (``recorded``)."""
    recorded = set(recorded)
    by_name: dict[str, list[Check]] = {}
    for c in checks:
        for name in c.signals:
            by_name.setdefault(name, []).append(c)

    def report(t: float, name: str, value: Any) -> None:
        for c in by_name.get(name, ()):
            c.on_signal(t, name, value, view)
        if recorder is not None and name in recorded:
            recorder.signal(t, name, value)
    return report


def _sim_constants(plan: dict, names: list) -> dict:
    """The robots' constants as ``scarab run --sim`` gives them: from the simulator's own profile,
    ``sim`` (its IR fit is the simulator's response), or the profile the spec names."""
    from ..khepera.config import robot_constants
    from ..khepera.options import robot_configs_from_args

    profiles = plan.get("robot_profiles", {})
    robots = {n: profiles.get("" if n is None else n) for n in names}
    configs = robot_configs_from_args([], robots, links=False, default_profile="sim")
    return {("" if n is None else n): robot_constants(cfg) for n, cfg in configs.items()}


def _open_log(path: str, case: Case, plan: dict, sources, names, signals, constants):
    """The recording of a run, as ``scarab run --record`` writes it (docs/logs.md)."""
    truth = None
    world = None
    if sources:
        truth = SimTruth(sources[0], names)
        world = log_world(case.world, case.world_file, sources[0].sim.seed)
    header = make_header(plan, case.params, world=world, truth_robots=truth.robots if truth else (),
                         signals=signals, constants=constants)
    return open_recorder(path, header, truth)


def _figures(view: RunView, names: list, summary, seed) -> dict[str, Any]:
    """The figures every run has: each driven robot's truth at the end, runtime errors, end, seed."""
    out: dict[str, Any] = {}
    if view.sim is not None:
        truth = view.sim.truth()
        for name, robot in zip(names, view.robots):
            g = truth[robot.index]
            prefix = f"{name}." if len(names) > 1 and name else ""
            out.update({prefix + "distance_mm": g.distance_mm, prefix + "contacts": g.contacts,
                        prefix + "contact_time": g.contact_time, prefix + "x": g.x, prefix + "y": g.y,
                        prefix + "heading": math.degrees(g.heading)})
    out.update({"runtime_errors": len(summary.faults), "t_end": summary.t_end, "seed": seed})
    return out


#: the figures of each driven robot, from the simulator's ground truth at the end
TRUTH_FIGURES = ("distance_mm", "contacts", "contact_time", "x", "y", "heading")


def figure_names(case: Case) -> list[str]:
    """The keys of ``run_case(case).figures``, in their order, without running it (for tables' columns)."""
    names = robot_names(case.plan)
    out: list[str] = []
    if case.world is not None:
        for name in names:
            prefix = f"{name}." if len(names) > 1 and name else ""
            out += [prefix + f for f in TRUTH_FIGURES]
    out += ["runtime_errors", "t_end", "seed"]
    checks = build_checks(case.expect, case.plan, case.world is not None, lambda loc, m: ScenarioError(m))
    for c in checks:
        out += [k for k in c.figure_keys() if k not in out]
    return out


def run_case(case: Case, log: str | None = None) -> Result:
    """Run ``case`` (on a virtual clock, as fast as the CPU allows) and judge it.

    Args:
        case: from :func:`make_case` or :func:`case_of`.
        log: also write the run's log there (``*.mcap`` or JSON lines, docs/logs.md), with
            the truth, the signals other tools know and those the assertions watch.
    """
    started = time.perf_counter()
    plan, names = case.plan, robot_names(case.plan)
    constants = _sim_constants(plan, names) if case.world is not None else None
    program = Program(plan, constants=constants)
    sources: list = []
    sim = None
    if case.world is not None:
        sources = make_sim_sources(case.world, names, seed=case.seed)
        sim = sources[0].sim
    robots = sources[0].robots if sources else []
    starts = [(r.cfg.start.x, r.cfg.start.y, math.radians(r.cfg.start.heading)) for r in robots]
    view = RunView(sim, robots, starts, case.world, [])
    checks = build_checks(case.expect, plan, sim is not None, lambda loc, m: ScenarioError(m))
    watched = list(dict.fromkeys(name for c in checks for name in c.signals))
    recorder = None
    recorded: list[str] = []
    if log is not None:
        watched = list(dict.fromkeys(known_signals(plan) + watched))
        recorded = [n for n in watched if not accumulates(plan, n)]  # replay computes those
        recorder = _open_log(log, case, plan, sources, names, recorded, constants or program.constants)
    hook = _refresh_hook(checks, view, recorder)
    if sources and hook is not None:
        sources[0].on_refresh = hook
    runs = Watched(program, watched, _report(checks, view, recorder, recorded)) if watched else program
    warnings: list[str] = []
    scripted = [ScriptedSource(case.inputs, "scenario", program.inputs)] if case.inputs else []
    clock = VirtualClock()
    if program.asyncs:  # their results come in as events, at the modelled time (docs/semantics.md)
        scripted.append(executor_for(program, clock))
    engine = Engine(runs, sources + scripted, clock, [recorder.output] if recorder else [], recorder,
                    on_warning=lambda s, m: warnings.append(f"{s}: {m}"))
    program.on_fault = engine.fault
    try:
        summary = engine.run(case.duration)
    finally:
        if recorder is not None:
            recorder.close(engine.summary.t_end, engine.summary.reason)
    view.faults, view.t_end = summary.faults, summary.t_end
    outcomes = [c.finish(view) for c in checks]
    figures = _figures(view, names, summary, sim.seed if sim is not None else None)
    for o in outcomes:
        figures.update(o.figures)
    return Result(case.name, all(o.passed for o in outcomes), outcomes, figures, summary.t_end,
                  time.perf_counter() - started, summary.reason, warnings)


def run_scenario(path: str, log: str | None = None, **overrides: Any) -> Result:
    """Load a scenario file, make its case (``overrides``: see :func:`make_case`) and run it."""
    from .case import make_case
    from .format import load_scenario

    return run_case(make_case(load_scenario(path), **overrides), log=log)


__all__ = ["Result", "TRUTH_FIGURES", "figure_names", "run_case", "run_scenario"]
