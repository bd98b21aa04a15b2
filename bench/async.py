"""Reaction time of a controller while an async computation runs: worker process vs thread vs none.

Usage: python bench/async.py [--seconds 20] [--rounds 2] [--work-ms 300]

A wall-avoiding controller (SimpleWanderer's rules, docs/sources.md) drives the
simulated robot of ``worlds/arena.yaml`` at real time (``WallClock(1)``, as
``scarab run --sim ... --speed 1``), IR refreshed every 25 ms.  Its *reaction* to each
sensor event is the time the engine takes to wake for the reading (from its refresh
time on the wall clock to the engine taking it: ``select`` and the GIL) plus the time
from the reading handed over (the end of ``SimSource.fire``) to the motor command
reaching the robot (``SimSource.deliver``): reading in, command out.  The simulator's
own physics and rays, between the two, are left out.  Three runs of the same controller, in interleaved rounds:

- *none*: no planning (the controller alone);
- *none, busy beside*: no planning, and beside it a process that only burns a processor
  (``while True: pass``), as the worker does: what any busy process costs the wake-ups;
- *worker*: plus ``route: {async: ..., on: replan}`` every 400 ms, a synthetic pure-Python
  CPU-bound computation of about ``--work-ms`` (folds over a range, calibrated first),
  run by ``WorkerExecutor`` in its worker process: the computation is busy most of the time;
- *thread*: the same computation in a thread of the controller's process (posting its
  result with ``bus.post``), to show what the GIL does to the controller;
- *worker, 200x200*: the navigation planner instead (``mesh_path_cells`` on a 200 x 200
  mesh, 20 % blocked and a wall across the middle, corner to corner) every 50 ms;
- *..., realtime*: two of the rows again as ``scarab run --realtime`` runs them
  (``scarab/runtime/realtime.py``: ``SCHED_FIFO`` for this process, not for the worker
  or the busy process; the waits' last 2 ms awake).

Every row freezes the collector's view of what start-up made (``gc.freeze``), as
``scarab run`` does.  Run it as root (or with an rtprio limit) for the realtime rows.

It also prints what a request would cost the tick if the worker were sent the values
the computation reads instead of the steps: pickling a value the size of a 200 x 200
mesh (40,000 squares).  Figures in bench/README.md.
"""
from __future__ import annotations

import argparse
import gc
import os
import pickle
import platform
import statistics
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from scarab.compiler import compile_text  # noqa: E402
from scarab.runtime.clock import WallClock  # noqa: E402
from scarab.runtime.engine import Engine  # noqa: E402
from scarab.runtime.executor import WorkerExecutor, failure, result  # noqa: E402
from scarab.runtime.program import Program, describe  # noqa: E402
from scarab.runtime.realtime import SPIN, enter_realtime  # noqa: E402
from scarab.runtime.source import Source  # noqa: E402
from scarab.sim import load_world, make_sim_sources  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIGNALS = """\
  left_near: infrared[0] > 300
  right_near: infrared[5] > 300
  front_near: max(infrared[2], infrared[3]) > 300
"""
MOTORS = """\
  motors: |
    if right_near or front_near then {left: -4, right: 4}
    else if left_near then {left: 4, right: -4}
    else {left: 8, right: 8}
"""


#: the 200 x 200 map of bench/nav.py's kind: 20 % of the squares blocked (a hash of the square's
#: number), a wall across the middle with a gap at its end; one point at each blocked square's centre
GRID = """\
functions:
  blocked: "\\\\i -> ((i * 2654435761) % 4294967296 % 100 < 20 or (i // 200 == 100 and i % 200 < 190)) and i != 0 and i != 39999"
params:
  grid: "mesh_add(mesh_make(30.0, 0.0, 0), map(\\\\i -> (float(i % 200) * 30.0 + 15.0, float(i // 200) * 30.0 + 15.0), filter(blocked, range(40000))))"
"""


def spec(planning: str, n: int) -> str:
    """The controller: with no planning, a synthetic computation (a fold of ``n``), or the 200 x 200 planner."""
    head, plan, out = "", "", ""
    if planning == "fold":
        work = f"fold(\\\\acc, x -> (acc * 31 + x + k) % 1000003, 0, range({n}))"
        plan = (f"  replan: {{every: 0.4s}}\n"
                f'  route: {{async: "sum(map(\\\\k -> {work}, range({REPEAT})))", on: replan}}\n')
    elif planning == "grid":
        # corner to corner, to one of 8 goals in turn: the planner's memo keeps 4, so each search is fresh
        head = GRID
        plan = ("  replan: {every: 50ms}\n  asked: {count: replan}\n"
                '  route: {async: "mesh_path_cells(grid, 0.0, (0, 0), (199, 199 - asked % 8))", on: replan}\n')
    if plan:
        out = "  route_out: route\n"
    return f"name: bench-async\n{head}signals:\n{SIGNALS}{plan}outputs:\n{MOTORS}{out}"


class ThreadExecutor(Source):
    """The computation in a thread of this process: for comparison only (the GIL is shared)."""

    realtime = True
    name = "thread"

    def __init__(self, program) -> None:
        self.program = program
        self.cond = threading.Condition()
        self.waiting: dict[int, tuple[int, tuple]] = {}
        self.stop = False

    def provides(self):
        return {n: self.program.inputs[n] for n in self.program.asyncs}

    def open(self, bus, wanted):
        self.bus = bus
        self.program.on_request = self._request
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _request(self, program, node, seq, args, now):
        with self.cond:
            name = program.names[node]
            self.waiting.pop(name, None)
            self.waiting[name] = (seq, program.S[node].compute, args)
            self.cond.notify()

    def _run(self):
        while True:
            with self.cond:
                while not self.waiting and not self.stop:
                    self.cond.wait()
                if self.stop:
                    return
                name = next(iter(self.waiting))
                seq, compute, args = self.waiting.pop(name)
            try:
                value = result(seq, compute(*args))
            except Exception as exc:
                value = failure(seq, describe(exc))
            self.bus.post(name, value)

    def idle(self):
        return False

    def close(self, reason):
        with self.cond:
            self.stop = True
            self.cond.notify()
        self.program.on_request = None


def timed(sim, clock):
    """Wrap the simulator source: for each reading, (woken, reacted) in seconds.

    A reading is due at its refresh time.  *woken*: from then until the engine takes it
    (it must wake from its ``select``, and get the GIL: a thread that computes delays
    that).  *reacted*: from the simulator handing the reading over (the end of
    ``fire``, after its physics and rays, which are the simulator's cost and are left
    out) to the controller's command reaching the robot (``deliver``).
    """
    marks, fire, deliver = [], sim.fire, sim.deliver
    state = {"woken": None, "t_in": None}

    def timed_fire(now):
        woken = clock.now() - now
        events = fire(now)
        state["woken"], state["t_in"] = woken, clock.now()
        return events

    def timed_deliver(now, outputs):
        if "motors" in outputs and state["woken"] is not None:
            marks.append((state["woken"], clock.now() - state["t_in"]))
            state["woken"] = None
        deliver(now, outputs)

    sim.fire, sim.deliver = timed_fire, timed_deliver
    return marks


def one_run(plan: dict, kind: str, seconds: float) -> tuple[list, int]:
    program = Program(plan)
    world = load_world(os.path.join(ROOT, "worlds", "arena.yaml"))
    sim = make_sim_sources(world, [None], seed=1)
    rt = kind.endswith(", realtime")
    kind = kind.removesuffix(", realtime")
    clock = WallClock(1.0, spin=SPIN if rt else 0.0)
    marks = timed(sim[0], clock)
    extra = ([] if kind.startswith("none") else
             [ThreadExecutor(program) if kind == "thread" else WorkerExecutor(program)])
    results = []
    engine = Engine(program, sim + extra, clock, [lambda t, n, v: results.append(v) if n == "route_out" else None])
    # "none, busy beside": no planning, and a process that only burns a processor, as the worker does
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if kind == "none, busy beside" else None
    if rt:
        refused = enter_realtime()
        assert refused is None, refused
    gc.freeze()  # as scarab run does: what start-up made is never gone through by the collector
    try:
        engine.run(seconds)
    finally:
        gc.unfreeze()
        if rt:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        if busy is not None:
            busy.kill()
            busy.wait()
    return marks, len(results)


#: the synthetic computation is this many folds over a range (a range holds a million items at most)
REPEAT = 4


def calibrate(work_ms: float) -> int:
    """The range length whose ``REPEAT`` folds take about ``work_ms`` in this process."""
    n = 50_000
    program = Program(compile_text(spec("fold", n)).ir)
    t = time.perf_counter()
    program.S[program.asyncs["route"]].compute()
    per = (time.perf_counter() - t) / n
    return min(1_000_000, int(work_ms / 1000 / per))


def compute_ms(plan: dict, args: tuple = ()) -> float:
    program = Program(plan)
    t = time.perf_counter()
    program.S[program.asyncs["route"]].compute(*args)
    return 1000 * (time.perf_counter() - t)


def pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--work-ms", type=float, default=300.0)
    args = ap.parse_args()
    print(f"python {platform.python_version()}, {platform.machine()}, nproc {os.cpu_count()}")
    n = calibrate(args.work_ms)
    fold, grid = compile_text(spec("fold", n)).ir, compile_text(spec("grid", 0)).ir
    none = compile_text(spec("none", 0)).ir
    plans = {"none": none, "none, busy beside": none, "worker": fold, "thread": fold, "worker, 200x200": grid,
             "none, busy beside, realtime": none, "worker, 200x200, realtime": grid}
    if os.sched_getscheduler(0) != os.SCHED_OTHER:
        raise SystemExit("run this bench at ordinary priority: its realtime rows take it themselves")
    print(f"synthetic: {REPEAT} folds over range({n}), {compute_ms(fold):.0f} ms here, asked every 400 ms; "
          f"200x200: mesh_path_cells corner to corner, {compute_ms(grid, (0,)):.0f} ms here, asked every 50 ms; "
          f"runs of {args.seconds:g} s at real time, {args.rounds} interleaved rounds")
    kinds = list(plans)
    marks: dict[str, list] = {k: [] for k in kinds}
    answers: dict[str, int] = {k: 0 for k in kinds}
    for _ in range(args.rounds):
        for kind in kinds:
            m, got = one_run(plans[kind], kind, args.seconds)
            marks[kind] += m
            answers[kind] += got
    print("| µs | reaction p50 | p99 | max | of it, waking p50 | p99 | reading in -> command out p50 | p99 "
          "| readings | results |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for kind in kinds:
        woke = [1e6 * a for a, _ in marks[kind]]
        ctl = [1e6 * b for _, b in marks[kind]]
        total = [a + b for a, b in zip(woke, ctl)]
        print(f"| {kind} | {statistics.median(total):.0f} | {pct(total, 0.99):.0f} | {max(total):.0f} "
              f"| {statistics.median(woke):.0f} | {pct(woke, 0.99):.0f} "
              f"| {statistics.median(ctl):.0f} | {pct(ctl, 0.99):.0f} | {len(total)} | {answers[kind]} |")
    mesh = [(i % 200, i // 200, i % 7) for i in range(40_000)]
    t = time.perf_counter()
    for _ in range(10):
        data = pickle.dumps(mesh, protocol=pickle.HIGHEST_PROTOCOL)
    step = ("input", 1.25, "infrared", [512, 3, 0, 0, 17, 1023, 0, 0])
    t2 = time.perf_counter()
    for _ in range(10000):
        pickle.dumps(step, protocol=pickle.HIGHEST_PROTOCOL)
    t3 = time.perf_counter()
    print(f"pickling a 40,000-square value: {100 * (t2 - t):.2f} ms ({len(data) >> 10} KiB); "
          f"one step (an IR reading): {100 * (t3 - t2):.2f} µs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
