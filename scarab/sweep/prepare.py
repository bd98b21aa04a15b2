"""A sweep made ready to run: one plan per param combination, the worlds loaded, the runs listed.

``prepare(sweep)`` checks everything that needs the spec and the worlds before a run
starts (param names and values, figure names, the robots of each world), with errors
located in the sweep file, and gives a :class:`SweepPlan`: the table's columns, every
run with its key and digest, and the :class:`Job` that each worker receives once (a
case per combination and world, the figures to collect).  A run is then only a
template's index and a seed, so nothing else is shipped per run.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..compiler.diagnostics import did_you_mean
from ..errors import ScarabError
from ..scenario import Case, Scenario, compile_plan, figure_names, load_scenario, make_case
from ..scenario.case import drives_robot
from ..scenario.expect import robot_names
from ..scenario.format import scenario_from
from ..sim import World, WorldError, assign_robots, load_world
from .format import Scalar, Sweep
from .table import DETAIL, DIGEST, FIXED, KEY, SEED, STATUS, WORLD, cell

#: figures left out of the table unless the sweep asks for them: the pose at the end, the end, the seed
NOT_BY_DEFAULT = ("x", "y", "heading", "t_end", "seed")


@dataclass(frozen=True)
class Job:
    """What every worker receives once: a case per (combination, world), and the figures to collect.

    ``templates[combo * worlds + world]`` is the case of that combination in that world;
    a run replaces its seed.
    """

    templates: tuple[Case, ...]
    figures: tuple[str, ...]


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its key (params, world, seed), its template, its seed and its digest."""

    key: str
    template: int
    seed: int | None
    cells: tuple[str, ...]
    digest: str


@dataclass
class SweepPlan:
    """A prepared sweep: its columns, its runs in the file's order, and the job for the workers."""

    sweep: Sweep
    params: list[str]
    combos: list[dict[str, Scalar]]
    worlds: list[str]
    job: Job
    runs: list[Run]

    @property
    def columns(self) -> list[str]:
        return [KEY, *self.params, WORLD, SEED, STATUS, DETAIL, *self.job.figures, DIGEST]

    @property
    def label(self) -> str:
        return self.sweep.label


def _as_scenario(sweep: Sweep) -> Scenario:
    """The scenario the sweep runs: its file, or one made of a spec sweep's own fields (located in the sweep)."""
    if sweep.scenario is not None:
        path = sweep.file(sweep.scenario)
        if not os.path.isfile(path):
            raise sweep.error(("scenario",), f"no such file: {path}")
        return load_scenario(path)
    spec = sweep.file(sweep.spec)
    if not os.path.isfile(spec):
        raise sweep.error(("spec",), f"no such file: {spec}")
    data: dict[str, Any] = {"name": sweep.label, ("plan" if spec.endswith(".json") else "spec"): sweep.spec,
                            "duration": sweep.duration,
                            "expect": sweep.expect or [{"runtime_errors": {"max": 0}}]}
    scenario = scenario_from(data)
    # its errors (an assertion's signal the spec lacks...) are the sweep file's, at the same keys
    scenario._root, scenario._path, scenario._text = sweep._root, sweep._path, sweep._text
    return scenario


def _source(scenario: Scenario) -> str:
    return scenario.file(scenario.spec or scenario.plan)


def _compile(sweep: Sweep, source: str, base: dict, combo: dict[str, Scalar]) -> dict:
    """The plan of one combination; a spec error is placed at the value that caused it."""
    try:
        return compile_plan(source, {**base, **combo})
    except ScarabError as exc:
        culprit = None
        for name, v in combo.items():  # find the one value the spec does not take on its own
            try:
                compile_plan(source, {**base, name: v})
            except ScarabError:
                culprit = name
                break
        values = sweep.param_values()
        at = ("params", culprit, values[culprit].index(combo[culprit])) if culprit and isinstance(
            sweep.params[culprit], list) else ("params", culprit) if culprit else ("params",)
        what = f"{culprit}={cell(combo[culprit])}" if culprit else ", ".join(f"{n}={cell(v)}" for n, v in combo.items())
        raise sweep.error(at, f"the spec does not compile with {what}:", cause=exc.render()) from None


def _worlds(sweep: Sweep, scenario: Scenario) -> list[tuple[str, World | None]]:
    """The worlds by label (their files' stems): the sweep's, else the scenario's, else none."""
    if sweep.worlds is None:
        if scenario.world is None:
            return [("", None)]
        return [(Path(scenario.world).stem, load_world(scenario.file(scenario.world)))]
    out: list[tuple[str, World | None]] = []
    for i, name in enumerate(sweep.worlds):
        path = sweep.file(name)
        if not os.path.isfile(path):
            raise sweep.error(("worlds", i), f"no such world file: {path}")
        label = Path(name).stem
        if any(label == seen for seen, _ in out):
            raise sweep.error(("worlds", i), f"worlds: two worlds are named '{label}' (a world is named by "
                              "its file's name): rename one file")
        out.append((label, load_world(path)))
    return out


def _figures(sweep: Sweep, names: list[str]) -> tuple[str, ...]:
    """The figures to collect: the sweep's (checked against the run's), else all but the end pose."""
    if sweep.figures is None:
        return tuple(n for n in names if n.rpartition(".")[2] not in NOT_BY_DEFAULT)
    for i, name in enumerate(sweep.figures):
        if name not in names:
            hint = did_you_mean(name, names)
            raise sweep.error(("figures", i), f"no figure '{name}' in these runs"
                              + (f": {hint}" if hint else f" (they have: {', '.join(names)})"))
        if name in sweep.figures[:i]:
            raise sweep.error(("figures", i), f"figures: '{name}' is given twice")
    return tuple(sweep.figures)


def _digest(case: Case, figures: tuple[str, ...]) -> str:
    """What a run depends on besides its seed: the plan, the world, the duration, the inputs, the assertions."""
    world = case.world.model_dump(mode="json") if case.world is not None else None
    what = {"plan": case.plan.get("digest") or case.plan, "world": world, "duration": case.duration,
            "inputs": repr(case.inputs), "expect": [e.model_dump(mode="json") for e in case.expect],
            "figures": list(figures)}
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=repr).encode("utf-8")).hexdigest()


def prepare(sweep: Sweep) -> SweepPlan:
    """Compile, load and list everything a sweep runs (see the module's docstring).

    Raises:
        SweepError, ScenarioError, SpecError, WorldError: located in the file at fault.
    """
    scenario = _as_scenario(sweep)
    source = _source(scenario)
    values = sweep.param_values()
    if values and source.endswith(".json"):
        raise sweep.error(("params",), "params need the spec, not a compiled plan: sweep a spec (.yaml)", key=True)
    base = dict(scenario.params)
    known = [p["name"] for p in compile_plan(source, base).get("params", [])]
    for name in values:
        if name not in known:
            hint = did_you_mean(name, known)
            raise sweep.error(("params", name), f"the spec has no param '{name}'"
                              + (f": {hint}" if hint else f" (its params: {', '.join(known) or 'none'})"), key=True)
    combos = [dict(zip(values, c)) for c in itertools.product(*values.values())]
    plans = [_compile(sweep, source, base, combo) for combo in combos]
    worlds = _worlds(sweep, scenario)
    if worlds[0][1] is None and drives_robot(plans[0]):
        raise sweep.error((), "this spec drives a robot: give the sweep worlds to run in (worlds: [worlds/arena.yaml])")
    for j, (label, world) in enumerate(worlds):
        if world is not None and sweep.worlds is not None:
            try:
                assign_robots(world, robot_names(plans[0]))
            except WorldError as exc:
                raise sweep.error(("worlds", j), exc.message) from None
    templates = tuple(make_case(scenario, params=combo, plan=plan, world=world, duration=sweep.duration)
                      for combo, plan in zip(combos, plans) for _, world in worlds)
    figures = _figures(sweep, figure_names(templates[0]))
    for name in values:
        if name in FIXED or name in figures:
            raise sweep.error(("params", name), f"a param named '{name}' would share its column with the "
                              f"{'figure' if name in figures else 'column'} of that name: sweep another param", key=True)
    job = Job(templates, figures)
    seeds = sweep.seed_values()
    runs = []
    for i, combo in enumerate(combos):
        for j, (label, world) in enumerate(worlds):
            template = i * len(worlds) + j
            digest = _digest(templates[template], figures)
            default = [scenario.seed if scenario.seed is not None else world.seed if world is not None else None]
            for seed in seeds or default:
                cells = tuple(cell(v) for v in combo.values()) + (label, cell(seed))
                key = " ".join([f"{n}={c}" for n, c in zip(combo, cells)] + [f"world={label}", f"seed={cell(seed)}"])
                run_digest = hashlib.sha256(f"{digest} {seed}".encode()).hexdigest()[:12]
                runs.append(Run(key, template, seed, (key,) + cells, run_digest))
    return SweepPlan(sweep, list(values), combos, [label for label, _ in worlds], job, runs)


__all__ = ["Job", "NOT_BY_DEFAULT", "Run", "SweepPlan", "prepare"]
