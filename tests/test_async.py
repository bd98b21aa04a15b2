"""The async form: computations off the tick, results as recorded events, supersession, failures.

On the virtual clock (``ModelledExecutor``) everything is exact.  On the wall clock
(``WorkerExecutor``) a deliberately slow pure computation (sums over a million-item
range, a few hundred milliseconds of pure Python) runs in the worker process while
scripted sensor events keep coming every 10 ms; the checks are on order and counts,
never on durations.
"""
from __future__ import annotations

import os
import signal

import pytest

from scarab.compiler import compile_file
from scarab.runtime.clock import VirtualClock, WallClock
from scarab.runtime.codegen import PlanError, plan_digest
from scarab.runtime.engine import Engine
from scarab.runtime.executor import ModelledExecutor, WorkerExecutor, executor_for
from scarab.runtime.program import Program
from scarab.runtime.record import ScriptedSource
from scarab.runtime.source import Source

SLOW = "sum(map(\\\\x -> x * x % 7, range(n))) + goal"  # ~150 ms of pure Python for n = 1,000,000

PLANNER = f"""
name: planner
inputs: {{goal: Int, n: {{type: Int, init: "1000"}}, sensor: Int}}
signals:
  path: {{async: "{SLOW}", init: "-1", latency: 200ms}}
  planning: {{pending: path}}
  seen: {{count: sensor}}
outputs:
  motors: "if planning then {{left: 0, right: 0}} else {{left: 2, right: 2}}"
  got: path
  answered: seen
"""


class Robot(Source):
    """A robot that only listens: it records its motor commands and the faults it is told of."""

    name = "robot"

    def __init__(self) -> None:
        self.faults: list[tuple[float, str]] = []
        self.motors: list = []

    def deliver(self, now, outputs):
        if "motors" in outputs:
            self.motors.append((round(now, 9), outputs["motors"]))

    def fault(self, now, message):
        self.faults.append((round(now, 9), message))


class Recorded:
    def __init__(self) -> None:
        self.events: list = []

    def event(self, t, name, value):
        self.events.append((t, name, value))


def run(plan: dict, events, clock=None, duration=None, executor=True, robot=None):
    """Run ``plan`` on scripted ``events``; (outputs, program, executor, recorded inputs)."""
    clock = clock or VirtualClock()
    program = Program(plan)
    sources = [ScriptedSource(events, "script", program.inputs)] + ([robot] if robot else [])
    ex = executor_for(program, clock) if executor else None
    if ex is not None:
        sources.append(ex)
    out: list = []
    rec = Recorded()
    engine = Engine(program, sources, clock, [lambda t, n, v: out.append((t, n, v))], rec)
    faults: list = []
    program.on_fault = lambda f: (faults.append(f), engine.fault(f))
    engine.run(duration)
    program.faults_seen = faults
    return out, program, ex, rec.events


def outputs(out, name):
    return [(round(t, 9), v) for t, n, v in out if n == name]


def plan_of(spec_file, text, name="spec.yaml"):
    return compile_file(spec_file(text, name)).ir


# ---- the form: plan, types, lint ---------------------------------------------------------
def test_an_async_signal_is_an_input_of_its_results_in_the_plan(spec_file):
    plan = plan_of(spec_file, PLANNER)
    node = next(n for n in plan["nodes"] if n["name"] == "path")
    assert (node["kind"], node["type"], node["opts"], node["triggers"]) == (
        "async", "Int", {"latency": 0.2}, sorted([plan["inputs"]["goal"]["id"], plan["inputs"]["n"]["id"]]))
    assert plan["inputs"]["path"] == {"id": node["id"], "type": "{request: Int, result: List (Int), error: String}"}
    assert Program(plan).asyncs == {"path": node["id"]}
    sampled = plan_of(spec_file, "name: s\ninputs: {a: Int, t: Bool}\nsignals:\n  r: {async: a * 2, on: t}\n"
                                 "outputs: {o: r}\n")
    r = next(n for n in sampled["nodes"] if n["name"] == "r")
    assert (list(r["exprs"]), r["opts"], r["over"], r["triggers"], r["reads"]) == (["sample"], {"latency": 0.1},
                                                                                 [1], [1], [0])


def test_a_plan_with_a_bad_async_node_is_refused(spec_file):
    plan = plan_of(spec_file, PLANNER)
    i = next(n["id"] for n in plan["nodes"] if n["name"] == "path")
    for key, value, what in (("opts", {"latency": -1.0}, "latency"), ("exprs", {}, "async expression")):
        bad = dict(plan, nodes=[dict(n, **{key: value}) if n["id"] == i else n for n in plan["nodes"]])
        bad["digest"] = plan_digest(bad)
        with pytest.raises(PlanError, match=f"^invalid plan: node {i}: {what}$"):
            Program(bad)
    j = next(n["id"] for n in plan["nodes"] if n["name"] == "planning")
    seen = next(n["id"] for n in plan["nodes"] if n["name"] == "seen")
    bad = dict(plan, nodes=[dict(n, over=[seen], triggers=[seen]) if n["id"] == j else n for n in plan["nodes"]])
    bad["digest"] = plan_digest(bad)
    with pytest.raises(PlanError, match="^invalid plan: its init pass failed: AttributeError"):
        Program(bad)



def test_async_mistakes_are_located_errors(spec_error):
    assert spec_error("""
        name: bad
        inputs: {a: Int}
        signals:
          r: {async: a * 2, init: "True"}
        outputs: {o: r}
    """) == (
        "spec.yaml:4:28: error: type mismatch: the init of 'r' must be Int, but it is Bool\n"
        ' 4 |   r: {async: a * 2, init: "True"}\n'
        "   |                            ^^^^")
    assert spec_error("""
        name: bad
        inputs: {a: Int}
        signals:
          r: {async: "{f: \\\\x -> x + a}"}
        outputs: {o: r.f(1)}
    """) == (
        "spec.yaml:4:3: error: async signal 'r' would hold a function; its results are recorded, "
        "so they must be plain data\n"
        ' 4 |   r: {async: "{f: \\\\x -> x + a}"}\n'
        "   |   ^\n"
        "  hint: numbers, strings, tags, lists, tuples, records and Maybe of them")
    assert spec_error("""
        name: bad
        inputs: {a: Int}
        signals:
          r: {pending: a}
        outputs: {o: r}
    """) == (
        "spec.yaml:4:16: error: 'a' is not an async signal\n"
        " 4 |   r: {pending: a}\n"
        "   |                ^\n"
        "  hint: pending: names a signal defined with async:")
    assert spec_error("""
        name: bad
        inputs: {a: Int}
        signals:
          r: {async: a, latency: 0s}
        outputs: {o: r}
    """) == (
        "spec.yaml:4:26: error: 'latency' must be a positive duration like 100ms, 3s or 2min, or a param, not '0s'\n"
        " 4 |   r: {async: a, latency: 0s}\n"
        "   |                          ^^")


def test_lint_warns_of_an_async_requested_at_every_sensor_reading(spec_file):
    plan = compile_file(spec_file("""
        name: w
        signals:
          near: max(infrared)
          r: {async: near * 2}
          t: {every: 1s}
          s: {async: near * 3, on: t}
        outputs: {o: "(r, s)"}
    """))
    assert [w.render() for w in plan.warnings] == [
        f"{plan.ir['path']}:4:14: warning [W008]: async 'r' is requested each time 'near' fires, which the "
        "robot's sensors drive: a newer request supersedes the one in flight, so its results may never come"
        "\n  hint: request less often: add 'on: replan' with replan: {every: 1s}"]


# ---- the virtual clock: modelled latency, exact ------------------------------------------
def test_on_the_virtual_clock_a_result_comes_latency_after_its_request(spec_file):
    plan = plan_of(spec_file, PLANNER)
    robot = Robot()
    out, program, ex, inputs = run(plan, [(1.0, "goal", 5), (1.1, "sensor", 1), (1.25, "sensor", 2)], robot=robot)
    assert isinstance(ex, ModelledExecutor)
    # the request at 1.0 stops the motors; the sensor events keep being answered; the result at 1.2
    assert outputs(out, "motors") == [(1.0, {"left": 0, "right": 0}), (1.2, {"left": 2, "right": 2})]
    assert outputs(out, "answered") == [(1.1, 1), (1.25, 2)]
    assert outputs(out, "got") == [(1.2, sum(x * x % 7 for x in range(1000)) + 5)]
    assert [(t, n) for t, n, _ in inputs] == [(1.0, "goal"), (1.1, "sensor"), (1.2, "path"), (1.25, "sensor")]
    assert inputs[2][2] == {"request": 1, "result": [sum(x * x % 7 for x in range(1000)) + 5], "error": ""}
    assert robot.motors == [(1.0, {"left": 0, "right": 0}), (1.2, {"left": 2, "right": 2})]
    assert ex.computed == 1


def test_a_newer_request_supersedes_one_in_flight(spec_file):
    plan = plan_of(spec_file, PLANNER)
    out, program, ex, inputs = run(plan, [(1.0, "goal", 1), (1.1, "goal", 2), (1.15, "goal", 3), (2.0, "goal", 4)])
    base = sum(x * x % 7 for x in range(1000))
    # one computation at a time: 1 runs until 1.2 and is dropped (2 and then 3 asked meanwhile);
    # 2 was replaced by 3 while it waited; 3 runs from 1.2 to 1.4
    assert outputs(out, "got") == [(1.4, base + 3), (2.2, base + 4)]
    assert outputs(out, "motors") == [(1.0, {"left": 0, "right": 0}), (1.4, {"left": 2, "right": 2}),
                                      (2.0, {"left": 0, "right": 0}), (2.2, {"left": 2, "right": 2})]
    assert ex.computed == 2  # the stale one is not computed at all
    assert [(t, v["request"]) for t, n, v in inputs if n == "path"] == [(1.4, 3), (2.2, 4)]


def test_an_async_of_constants_is_requested_at_start_and_two_share_the_worker(spec_file):
    plan = plan_of(spec_file, """
        name: two
        inputs: {a: Int}
        signals:
          first: {async: "6 * 7", latency: 1s}
          second: {async: a + 1, latency: 0.5s}
          busy: {pending: second}
        outputs: {o: "(first, second, busy)"}
    """)
    out, *_ = run(plan, [(0.2, "a", 10)])
    # first runs from 0 to 1; second, asked at 0.2, waits for it and runs from 1 to 1.5
    assert outputs(out, "o") == [(0.2, (0, 0, True)), (1.0, (42, 0, True)), (1.5, (42, 11, False))]


def test_a_failed_computation_is_a_runtime_error_of_the_async_signal_and_stops_the_robot(spec_file):
    path = spec_file("""
        name: failing
        inputs: {k: Int}
        signals:
          ratio: {async: 100 // k, init: "7"}
          planning: {pending: ratio}
        outputs:
          motors: "if planning then {left: 0, right: 0} else {left: ratio, right: ratio}"
    """)
    plan = compile_file(path).ir
    robot = Robot()
    out, program, _, _ = run(plan, [(1.0, "k", 0), (2.0, "k", 50)], robot=robot)
    [f] = program.faults_seen
    assert (f.t, f.node, f.location, f.message) == (1.1, "ratio", f"{path}:4:3", "integer division by zero")
    assert robot.faults == [(1.1, f"{path}:4:3: integer division by zero")]
    # the failure answers the request (planning becomes False); ratio keeps its value, 7
    assert outputs(out, "motors") == [(1.0, {"left": 0, "right": 0}), (1.1, {"left": 7, "right": 7}),
                                      (2.0, {"left": 0, "right": 0}), (2.1, {"left": 2, "right": 2})]
    assert program.value("ratio") == 2


def test_a_computation_has_the_work_of_a_tick_of_its_own(spec_file):
    # heavy's tick goes through 9 million list items of its 10 million; the computation it
    # asked in that tick goes through 8.1 million more: it runs on a budget of its own, not on what is left
    plan = plan_of(spec_file, """
        name: work
        inputs: {go: Int}
        signals:
          heavy: 'sum(map(\\i -> len(range(1000000)), range(go)))'
          total: {async: 'sum(map(\\i -> len(range(100000 * go)), range(go)))', on: go}
        outputs: {h: heavy, t: total}
    """)
    out, program, _, _ = run(plan, [(1.0, "go", 9)])
    assert program.faults_seen == []
    assert outputs(out, "t") == [(1.1, 8_100_000)]
    # and a computation that goes through more than a tick may is a runtime error in words
    out, program, _, _ = run(plan, [(1.0, "go", 10)])
    assert [(f.node, f.message) for f in program.faults_seen] == [
        ("heavy", "this tick goes through more than 10,000,000 list items (the most one tick may do)"),
        ("total", "this tick goes through more than 10,000,000 list items (the most one tick may do)")]


def test_lockstep_runs_with_an_async_signal_are_the_same_bit_for_bit_and_replay(spec_file):
    from scarab.sim import load_world, make_sim_sources

    plan = plan_of(spec_file, """
        name: planned
        signals:
          replan: {every: 0.5s}
          target: {async: "max(infrared) * 2 + len(range(200000))", on: replan, latency: 300ms}
          planning: {pending: target}
        outputs:
          motors: "if planning then {left: 0, right: 0} else {left: 3, right: 3 + target % 2}"
          target_out: target
    """)
    world = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "worlds", "arena.yaml")
    runs = []
    for _ in range(2):
        program = Program(plan)
        clock = VirtualClock()
        sim = make_sim_sources(load_world(world), [None], seed=3)
        out, rec = [], Recorded()
        Engine(program, sim + [executor_for(program, clock)], clock, [lambda t, n, v: out.append((t, n, v))],
               rec).run(3.0)
        runs.append((out, rec.events))
    assert runs[0] == runs[1]
    assert len(outputs(runs[0][0], "target_out")) == 5  # asked at 0.5, 1.0, ... 2.5; answered 0.3 s later
    replayed, *_ = run(plan, runs[0][1], executor=False, duration=3.0)
    assert replayed == runs[0][0]


# ---- the wall clock: a worker process ------------------------------------------------------
SENSORS = [(0.3 + 0.01 * i, "sensor", i) for i in range(80)]  # every 10 ms from 0.3 s to 1.09 s


def test_a_slow_computation_runs_while_the_controller_keeps_answering(spec_file):
    plan = plan_of(spec_file, PLANNER)
    events = sorted(SENSORS + [(0.35, "n", 1_000_000), (0.36, "goal", 1), (0.37, "goal", 2)])
    robot = Robot()
    out, program, ex, inputs = run(plan, events, clock=WallClock(), robot=robot)
    assert isinstance(ex, WorkerExecutor) and ex.proc is None  # the worker is gone after the run
    # every sensor event was answered, in order, while the computations ran
    assert [v for _, v in outputs(out, "answered")] == list(range(1, 81))
    # 0.35 and 0.36 asked with n = 1,000,000 and were superseded by 0.37's request: one result only
    base = sum(x * x % 7 for x in range(1_000_000))
    [(t_got, got)] = outputs(out, "got")
    assert got == base + 2
    order = [n for _, n, _ in inputs]
    i_req, i_got = order.index("goal") + 1, order.index("path")
    assert order[i_req:i_got].count("sensor") >= 3  # sensor events came between the request and its result
    assert [v for _, v in robot.motors] == [{"left": 0, "right": 0}, {"left": 2, "right": 2}]
    assert robot.motors[1][0] == round(t_got, 9)
    # record, then replay without computing: the same outputs, bit for bit
    replayed, *_ = run(plan, inputs, executor=False)
    assert replayed == out


def test_a_failure_in_the_worker_is_a_runtime_error_with_its_words(spec_file):
    plan = plan_of(spec_file, """
        name: failing
        inputs: {k: Int, sensor: Int}
        signals:
          ratio: {async: "len(range(k * 1000000))"}
        outputs: {o: ratio, s: sensor}
    """)
    robot = Robot()
    out, program, _, inputs = run(plan, [(0.2, "k", 2), (0.5, "sensor", 1)], clock=WallClock(), robot=robot)
    [f] = program.faults_seen
    assert (f.node, f.message) == ("ratio", "range of 2,000,000 numbers is longer than the limit of 1,000,000")
    assert robot.faults == [(round(f.t, 9), f"{f.location}: {f.message}")]
    assert [v for _, n, v in inputs if n == "ratio"] == [
        {"request": 1, "result": [], "error": "range of 2,000,000 numbers is longer than the limit of 1,000,000"}]
    assert outputs(out, "o") == []


def test_a_worker_that_dies_fails_its_requests_and_the_later_ones(spec_file):
    plan = plan_of(spec_file, PLANNER)
    program = Program(plan)
    ex = WorkerExecutor(program)
    robot = Robot()

    class Killer(Source):
        """Kills the worker at 0.45 s, before the request made at 0.41 s can be answered."""

        name = "killer"

        def next_due(self):
            return 0.45 if ex.proc is not None and not hasattr(self, "done") else None

        def fire(self, now):
            self.done = True
            os.kill(ex.proc.pid, signal.SIGKILL)
            return []

    events = [(0.4, "n", 1_000_000), (0.41, "goal", 1), (1.2, "goal", 2), (1.3, "sensor", 1)]
    out, faults = [], []
    engine = Engine(program, [ScriptedSource(events, "s", program.inputs), Killer(), robot, ex], WallClock(),
                    [lambda t, n, v: out.append((t, n, v))])
    program.on_fault = lambda f: (faults.append(f), engine.fault(f))
    engine.run(2.0)
    why = "its worker process stopped (killed by signal 9)"
    assert [(f.node, f.message) for f in faults] == [("path", why), ("path", why)]
    assert [m for _, m in robot.faults] == [f"{faults[0].location}: {why}"] * 2
    assert 0.45 <= faults[0].t < 1.2 <= faults[1].t  # the later request fails when it is made
    assert [v for _, v in outputs(out, "motors")] == [{"left": 0, "right": 0}, {"left": 2, "right": 2}] * 2
    assert outputs(out, "got") == [] and program.value("path") == -1
    assert ex.proc is None


def test_scarab_run_at_real_time_records_results_and_replay_matches(tmp_path, spec_file):
    import subprocess
    import sys

    spec = spec_file(PLANNER)
    events = tmp_path / "e.jsonl"
    events.write_text('{"t": 0.1, "input": "goal", "value": 3}\n{"t": 0.2, "input": "sensor", "value": 1}\n')
    log = tmp_path / "run.log"
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    r = subprocess.run([sys.executable, "-m", "scarab", "run", spec, "--inputs", str(events), "--speed", "1",
                        "--record", str(log)], cwd=root, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert '"signal": "got", "value": ' + str(sum(x * x % 7 for x in range(1000)) + 3) in r.stdout
    assert "run ended (no more events) at t=" in r.stderr  # an answered executor does not keep the run alive
    rep = subprocess.run([sys.executable, "-m", "scarab", "replay", str(log), "--check"], cwd=root,
                         capture_output=True, text=True, timeout=60)
    assert (rep.returncode, rep.stdout) == (0, r.stdout), rep.stderr
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"t": 0.1, "input": "path", "value": {"request": 1, "result": [3], "error": ""}}\n')
    r = subprocess.run([sys.executable, "-m", "scarab", "run", spec, "--inputs", str(bad)], cwd=root,
                       capture_output=True, text=True, timeout=60)
    assert (r.returncode, r.stderr) == (1, f"error: {bad}:1: the spec has no input 'path' (its inputs: goal, n, sensor)\n")


MESH = """
name: navigating
inputs: {seen: "List (Float, Float)", go: Bool}
signals:
  mesh: {fold: seen, init: "mesh_make(30.0, 1.0, 0)", step: "mesh_add(mesh, seen)"}
  path: {async: "mesh_path_cells(mesh, 0.0, (0, 0), (9, 0))", on: go, init: Nothing}
outputs:
  cost: with_default((-1.0, []), path)[0]
"""


def test_a_planner_on_a_mesh_plans_off_the_tick_on_both_clocks(spec_file):
    plan = plan_of(spec_file, MESH)
    wall = [(0.1, "seen", [(15.0 + 30.0 * 5, 15.0 + 30.0 * j) for j in range(-3, 4)]), (0.2, "go", True),
            (0.3, "seen", [(15.0 + 30.0 * 5, 15.0 + 30.0 * j) for j in [*range(-9, -3), *range(4, 10)]]),
            (0.4, "go", True)]
    virtual, *_ = run(plan, wall)
    real, _, ex, inputs = run(plan, wall, clock=WallClock())
    # around a wall of 7 squares, then of 19: the worker's mesh is built from the same steps
    # (the first request may be superseded on the wall clock, while the worker starts)
    costs, got = [v for _, v in outputs(virtual, "cost")], [v for _, v in outputs(real, "cost")]
    assert len(costs) == 2 and costs[0] < costs[1]
    assert got[-1] == costs[-1] and set(got) <= set(costs)
    assert isinstance(ex, WorkerExecutor)
    replayed, *_ = run(plan, inputs, executor=False)
    assert replayed == real


class Swapper(Source):
    """Asks the engine, through its bus, for a swap of plans at each given time."""

    name = "swapper"

    def __init__(self, swaps) -> None:
        self.swaps = list(swaps)

    def open(self, bus, wanted):
        self.bus = bus

    def next_due(self):
        return self.swaps[0][0] if self.swaps else None

    def fire(self, now):
        self.bus.swap(self.swaps.pop(0)[1])
        return []


TWICE = """
name: twice
inputs: {goal: Int, sensor: Int, n: {type: Int, init: "1000"}}
signals:
  path: {async: "sum(map(\\\\x -> x % 7, range(n))) * 0 + goal * FACTOR", on: goal, latency: 200ms}
  planning: {pending: path}
outputs:
  got: path
  busy: planning
"""


@pytest.mark.parametrize("wall", [False, True])
def test_requests_in_flight_go_on_across_a_swap_and_the_worker_swaps_too(spec_file, wall):
    old, new = (plan_of(spec_file, TWICE.replace("FACTOR", k), f"{k}.yaml") for k in ("2", "3"))
    program = Program(old)
    clock = WallClock() if wall else VirtualClock()
    # asked with the old plan at 0.2 (on the wall clock over a million items, so that it runs
    # across the swap at 0.25), then with the new one at 1.5
    events = ([(0.1, "n", 1_000_000)] if wall else []) + [(0.2, "goal", 5), (1.5, "goal", 7)]
    out: list = []
    engine = Engine(program, [ScriptedSource(events, "s", program.inputs), Swapper([(0.25, new)]),
                              executor_for(program, clock)], clock,
                    [lambda t, n, v: out.append((round(t, 9), n, v))])
    engine.run(3.0)
    assert engine.summary.swaps == 1
    # the request in flight is answered under the new plan, with what it was asked (5 * 2);
    # the next one is computed by the new plan (7 * 3): in the worker too, which swapped
    assert [v for _, n, v in out if n == "got"] == [10, 21]
    assert [v for _, n, v in out if n == "busy"] == [True, False, True, False]
    if not wall:
        assert [t for t, n, _ in out if n == "got"] == [0.4, 1.7]


def test_a_signal_asked_more_often_than_it_answers_is_warned_of_once(spec_file):
    plan = plan_of(spec_file, PLANNER)
    program = Program(plan)
    warnings, out = [], []
    events = [(1.0 + 0.15 * i, "goal", i) for i in range(8)]  # every 150 ms, and each takes 200 ms
    Engine(program, [ScriptedSource(events, "s", program.inputs), ModelledExecutor(program)], VirtualClock(),
           [lambda t, n, v: out.append((n, v))], on_warning=lambda s, m: warnings.append((s, m))).run(5.0)
    assert warnings == [("async", "'path': 3 results in a row were stale before they came (a newer request was "
                                  "made while each ran): it is asked more often than it can answer; ask less "
                                  "often (on: a slower timer)")]
    assert [v for n, v in out if n == "got"] == [sum(x * x % 7 for x in range(1000)) + 7]  # the last one only
