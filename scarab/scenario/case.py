"""A scenario made ready to run: the plan compiled, the world loaded, inputs and assertions checked.

A :class:`Case` is plain data (a plan dict, a ``World``, tuples), so it pickles: a sweep
compiles once per param combination and ships cases to worker processes, where
``run_case`` needs neither the scenario file nor the compiler.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from ..runtime.codegen import PlanError
from ..runtime.typecheck import EventsError, check_value
from ..sim import INPUT_TYPES, World, WorldError, assign_robots, check_world, load_world
from ..sim.world import Pose
from .expect import build_checks, robot_names
from .format import Expect, Scenario, StartPose, scenario_from


@dataclass(frozen=True)
class Case:
    """Everything one deterministic run needs (see ``run_case``).

    Args:
        name: printed in results.
        plan: the compiled plan (``Plan.ir``).
        world: the world, start overrides applied; None for a run on scripted inputs only.
        duration: simulated seconds.
        seed: the simulator's noise seed; None: the world's.
        inputs: scripted input events ``(t, name, value)``, values as the runtime holds them.
        expect: the assertions (``Expect`` models, checked against the plan).
        params: the param overrides the plan was compiled with, for a log's header.
        world_file: where the world came from, for a log's header.
    """

    name: str
    plan: dict
    world: World | None
    duration: float
    seed: int | None = None
    inputs: tuple = ()
    expect: tuple[Expect, ...] = ()
    params: Mapping[str, str] = field(default_factory=dict)
    world_file: str = ""


def param_text(value: Any) -> str:
    """A param value from a scenario or a sweep as the expression text the compiler takes."""
    if isinstance(value, bool):
        return "True" if value else "False"
    return value if isinstance(value, str) else repr(value)


def compile_plan(spec: str, params: Mapping[str, Any] | None = None) -> dict:
    """A plan from a spec (compiled with ``params``) or from a ``.plan.json`` (no params).

    Raises:
        SpecError: the spec has errors (located in the spec).
        PlanError: the plan file cannot be read.
    """
    if spec.endswith(".json"):
        try:
            with open(spec, encoding="utf-8") as fh:
                return json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise PlanError(f"cannot read plan {spec}: {exc}") from None
    from ..compiler import compile_file

    return compile_file(spec, {k: param_text(v) for k, v in (params or {}).items()}, lint=False).ir


def with_start(world: World, plan: dict, start: StartPose, fail) -> World:
    """A copy of ``world`` where the spec's first robot starts at ``start`` (fields left out: the world's).

    Raises:
        what ``fail(message)`` makes, when the robot would start outside the arena or in a wall.
    """
    index = assign_robots(world, robot_names(plan))[0]
    cfg = world.robots[index]
    pose = Pose(x=cfg.start.x if start.x is None else start.x, y=cfg.start.y if start.y is None else start.y,
                heading=cfg.start.heading if start.heading is None else start.heading)
    moved = world.model_copy(update={"robots": [r.model_copy(update={"start": pose}) if i == index else r
                                                for i, r in enumerate(world.robots)]})
    moved._root = None  # its errors are the scenario's now
    try:
        check_world(moved)
    except WorldError as exc:
        raise fail(exc.message) from None
    return moved


def _existing(scenario: Scenario, key: str) -> str:
    """The path a scenario's field names, relative to the scenario; an error there when it is missing."""
    path = scenario.file(getattr(scenario, key))
    if not os.path.isfile(path):
        raise scenario.error((key,), f"no such file: {path}")
    return path


def _inputs(scenario: Scenario, plan: dict, world: World | None) -> tuple:
    """The scenario's scripted inputs, checked against the plan's inputs."""
    types = {name: spec["type"] for name, spec in plan["inputs"].items()}
    simulated = _robot_names(plan, INPUT_TYPES)
    if isinstance(scenario.inputs, str):
        from ..runtime.record import read_events

        events = read_events(_existing(scenario, "inputs"), types)
        items = [(t, n, v, ("inputs",)) for t, n, v in events]
    else:
        items = []
        for i, e in enumerate(scenario.inputs):
            at = ("inputs", i)
            if e.input not in types:
                raise scenario.error(at + ("input",), f"the spec has no input '{e.input}' "
                                     f"(its inputs: {', '.join(sorted(types)) or 'none'})")
            try:
                value = check_value(e.value, types[e.input], f"input '{e.input}'")
            except EventsError as exc:
                raise scenario.error(at + ("value",), str(exc)) from None
            items.append((e.t, e.input, value, at))
    for t, name, _, at in items:
        if world is not None and name in simulated:
            raise scenario.error(at, f"'{name}' comes from the simulator: script the spec's own inputs "
                                 "or the host's (keys.*, mouse.click)")
    return tuple((t, n, v) for t, n, v, _ in items)


def make_case(scenario: Scenario, *, params: Mapping[str, Any] | None = None, seed: int | None = None,
              world: World | None = None, duration: float | None = None, plan: dict | None = None,
              spec: str | None = None) -> Case:
    """The scenario as a :class:`Case`, with any of its fields replaced (a sweep's params, seed, world...).

    Args:
        scenario: from :func:`load_scenario`.
        params: param overrides on top of the scenario's (names to values or expression text).
        seed, world, duration: instead of the scenario's.
        plan: an already compiled plan (the scenario's spec is then not compiled again).
        spec: another spec or plan file to test (a path as given, not relative to the scenario).

    Raises:
        ScenarioError: a name or value the plan does not have, located in the scenario.
        SpecError, PlanError, WorldError, EventsError: the spec, plan, world or inputs file is wrong.
    """
    merged = {**scenario.params, **(params or {})}
    world_file = scenario.file(scenario.world) if scenario.world and world is None else ""
    if plan is None:
        source = spec or _existing(scenario, "spec" if scenario.spec else "plan")
        if source.endswith(".json") and merged:
            raise scenario.error(("params",), "params need the spec, not a compiled plan: give spec: instead of plan:")
        plan = compile_plan(source, merged)
    if world is None and scenario.world is not None:
        world = load_world(_existing(scenario, "world"))
    if world is None and drives_robot(plan):
        raise scenario.error((), "this spec drives a robot: give the scenario a world (world: worlds/arena.yaml)")
    if world is not None:
        try:
            assign_robots(world, robot_names(plan))
        except WorldError as exc:
            raise scenario.error(("world",), exc.message) from None
    if scenario.start is not None:
        if world is None:
            raise scenario.error(("start",), "start needs a world")
        world = with_start(world, plan, scenario.start, lambda m: scenario.error(("start",), m))
    build_checks(scenario.expect, plan, world is not None, lambda loc, m: scenario.error(loc, m))
    length = scenario.duration if duration is None else duration
    if not (length > 0 and math.isfinite(length)):
        raise ValueError(f"a duration must be a positive number of seconds, not {length!r}")
    return Case(name=scenario.label, plan=plan, world=world, duration=float(length), seed=seed if seed is not None
                else scenario.seed, inputs=_inputs(scenario, plan, world), expect=tuple(scenario.expect),
                params={k: param_text(v) for k, v in merged.items()},
                world_file=world_file)


def _robot_names(plan: dict, names) -> set[str]:
    """``names`` qualified for each of the plan's robots (``infrared``, ``west.infrared``...)."""
    return {f"{r}.{k}" if r else k for r in robot_names(plan) for k in names}


def drives_robot(plan: dict) -> bool:
    """Whether the plan reads a robot's sensors or drives its outputs (so it needs a world to run in)."""
    return bool(_robot_names(plan, INPUT_TYPES) & set(plan["inputs"])
                or _robot_names(plan, ("motors", "leds")) & set(plan.get("outputs", {})))


def case_of(spec: str, world: World | str | None, duration: float, *, params: Mapping[str, Any] | None = None,
            seed: int | None = None, inputs: Sequence[Mapping[str, Any]] = (), start: Mapping[str, float] | None = None,
            expect: Sequence[Mapping[str, Any]] = (), name: str | None = None) -> Case:
    """A case built in Python rather than read from a file, with the fields of a scenario file.

    ``spec`` is a spec or a ``.plan.json`` path; ``world`` a path, a ``World`` or None;
    ``inputs`` and ``expect`` are written as in a scenario file
    (``{"t": 5, "input": "mouse.click", "value": [300, 400]}``, ``{"distance": {"min": 3000}}``).

    Raises:
        ScenarioError: a field that is wrong (not located: there is no file).
    """
    data: dict[str, Any] = {"name": name or spec, ("plan" if spec.endswith(".json") else "spec"): spec,
                            "duration": duration, "seed": seed, "params": dict(params or {}),
                            "inputs": list(inputs), "expect": list(expect) or [{"runtime_errors": {"max": 0}}]}
    if start is not None:
        data["start"] = dict(start)
    if isinstance(world, str):
        data["world"] = world
    return make_case(scenario_from(data), world=world if isinstance(world, World) else None)


__all__ = ["Case", "case_of", "compile_plan", "drives_robot", "make_case", "param_text", "with_start"]
