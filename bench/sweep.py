"""Runs per second of a sweep: one process in a loop, 1 and 2 local worker processes, Ray with 2 actors.

The runs: the wanderer in the obstacle arena for 60 simulated seconds without a
contact (as ``tests/scenarios/wanderer_arena.yaml`` has it), RUNS (60) seeds.  Each
round makes the same runs five ways, in turn, so that a busy spell of this shared
machine falls on all of them alike:

* ``loop``: ``run_row`` on each case in this process, one after the other: the baseline;
* ``jobs 1``, ``jobs 2``: ``run_sweep`` on ``LocalBackend(1)`` and ``(2)``: the workers
  started (each in a session of its own), the job shipped, every row written and
  synced, the workers stopped;
* ``jobs 2, one session``: the same with the workers in this process's session
  (``own_session=False``), as they were before: all of them one CPU share;
* ``ray``: ``run_sweep`` on ``RayBackend`` with 2 actors, on a local Ray started once
  before the rounds (``ray.init(num_cpus=2)``; its start-up is reported apart).
  ``--no-ray`` leaves it out.

``--load N`` starts N processes that only spin, in a session of their own, for the
whole bench: a stand-in for another user's busy command (a test suite) that this
shared machine may or may not have at the time.

Wall time: of the whole sweep (start-up included), and runs per second once running
(from the first row to the last).  CPU time, which the other users of the machine do
not change: each worker writes, for each run, the CPU time of the run and its process's
CPU time before and after it (``process_time``: all its threads); so the CPU a worker
spends besides its runs once running (receiving, answering, Ray's threads) and before
its first run (starting) are known; and this process's own (the driver: compiling
aside, sending runs, writing rows).  The load: the machine's busy CPU time
(``/proc/stat``) from the start to the last row, less the runs' and the driver's, is
what the cores did besides: the other users' work, and Ray's processes.  Medians over
ROUNDS (5).

Usage: ``python bench/sweep.py [--runs 60] [--rounds 5] [--duration 60] [--load N] [--no-ray]``.
"""
from __future__ import annotations

import argparse
import glob
import logging
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scarab.sweep import LocalBackend, RayBackend, parse_sweep, prepare, run_row, run_sweep  # noqa: E402
from scarab.sweep.work import Row  # noqa: E402

#: a round is quiet when, in each way, the rest of the machine used less than this many cores
QUIET = 0.25
CPU_DIR = os.environ.setdefault("SCARAB_BENCH_CPU_DIR", tempfile.mkdtemp(prefix="sweep-bench-"))


def measured(case, figures) -> Row:
    """``run_row``; appends ``process CPU before, after, the run's CPU`` to this worker's file in CPU_DIR."""
    before = time.process_time()
    row = run_row(case, figures)
    after = time.process_time()
    with open(os.path.join(os.environ["SCARAB_BENCH_CPU_DIR"], f"{os.getpid()}.cpu"), "a") as fh:
        fh.write(f"{before} {after}\n")
    return row


def workers_cpu() -> tuple[float, float, float]:
    """From the files the workers wrote since the last call (then emptied): the runs' CPU seconds,
    the workers' CPU besides their runs between their first run and their last, and before the first."""
    runs = besides = start = 0.0
    for path in glob.glob(os.path.join(CPU_DIR, "*.cpu")):
        with open(path) as fh:
            lines = [tuple(map(float, line.split())) for line in fh if line.strip()]
        os.remove(path)
        mine = sum(b - a for a, b in lines)
        runs += mine
        besides += (lines[-1][1] - lines[0][0]) - mine
        start += lines[0][0]
    return runs, besides, start


def machine_busy() -> float:
    """CPU seconds the whole machine has been busy (all cores, all processes) since it booted."""
    with open("/proc/stat") as fh:
        fields = [int(x) for x in fh.readline().split()[1:]]
    idle = fields[3] + fields[4]  # idle, iowait
    return (sum(fields[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def tree_cpu() -> dict[int, float]:
    """The CPU seconds (user and system) of this process and of each process it started, by pid."""
    parent, cpu = {}, {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/stat") as fh:
                stat = fh.read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        parent[int(pid)] = int(fields[1])
        cpu[int(pid)] = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    mine, todo = {}, [os.getpid()]
    while todo:
        pid = todo.pop()
        mine[pid] = cpu.get(pid, 0.0)
        todo += [c for c, p in parent.items() if p == pid]
    return mine


def one_way(name: str, plan, out_dir: str, backend=None) -> dict:
    """One sweep of the plan's runs, ``name`` way; its figures."""
    busy0, cpu0, wall0 = machine_busy(), time.process_time(), time.perf_counter()
    stamps: list[float] = []
    last: dict = {}

    def row_done(run=None, row=None) -> None:
        stamps.append(time.perf_counter())
        if len(stamps) == len(plan.runs):  # the machine up to the last row, before the workers stop
            last["busy"], last["driver"] = machine_busy(), time.process_time()

    if backend is None:  # the loop in this process
        for run in plan.runs:
            row = run_row(replace(plan.job.templates[run.template], seed=run.seed), plan.job.figures)
            assert row.status == "pass", row
            row_done()
        runs, besides, start, driver = time.process_time() - cpu0, 0.0, 0.0, 0.0
    else:
        path = os.path.join(out_dir, f"{name.replace(' ', '')}.csv")
        outcome = run_sweep(plan, path, backend, on_row=row_done)
        assert outcome.all_passed, outcome.rows
        os.remove(path)
        runs, besides, start = workers_cpu()
        driver = last["driver"] - cpu0
    span = stamps[-1] - wall0
    n = len(stamps)
    return {"wall": time.perf_counter() - wall0, "rate": n / (time.perf_counter() - wall0),
            "steady": (n - 1) / (stamps[-1] - stamps[0]), "run_ms": runs / n * 1000,
            "besides_ms": besides / n * 1000, "driver_ms": driver / n * 1000, "start": start,
            "got": runs / span, "rest": max(0.0, last["busy"] - busy0 - runs - driver) / span,
            "first": stamps[0] - wall0}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=60)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--load", type=int, default=0, help="spinning processes in a session of their own")
    ap.add_argument("--no-ray", action="store_true", help="leave Ray out")
    args = ap.parse_args()
    plan = prepare(parse_sweep(f"spec: {ROOT}/specs/wanderer.yaml\nworlds: [{ROOT}/worlds/arena.yaml]\n"
                               f"seeds: {args.runs}\nduration: {args.duration}\n"
                               "expect: [{contacts: {max: 0}}]\nfigures: [distance_mm, contacts]\n"))
    ways = {"loop": None, "jobs 1": LocalBackend(1, measured), "jobs 2": LocalBackend(2, measured),
            "jobs 2, one session": LocalBackend(2, measured, own_session=False)}
    note = ""
    if not args.no_ray:
        import ray
        import ray.cloudpickle

        t = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False)
        ray_start = time.perf_counter() - t
        time.sleep(2.0)  # let its start settle, then what its processes use while no sweep runs
        before, t0 = tree_cpu(), time.perf_counter()
        time.sleep(3.0)
        after = tree_cpu()
        ray_idle = sum(c - before[p] for p, c in after.items() if p in before) / (time.perf_counter() - t0)
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the actors get `measured` by value
        ways["ray"] = RayBackend("auto", 2, measured)
        note = f"; ray.init took {ray_start:.2f} s; Ray's processes use {ray_idle:.3f} cores while idle"
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
                for _ in range(args.load)]
    print(f"Python {platform.python_version()}, {os.cpu_count()} cores, {len(plan.runs)} runs of "
          f"{args.duration:g} s (wanderer, arena) a way, {args.rounds} rounds, {args.load} spinning "
          f"processes beside{note}", flush=True)
    run_row(plan.job.templates[0], plan.job.figures)  # warm this process's imports
    got: dict[str, list[dict]] = {w: [] for w in ways}
    try:
        with tempfile.TemporaryDirectory() as out_dir:
            for r in range(args.rounds):
                load = os.getloadavg()[0]
                line = []
                for name, backend in ways.items():
                    f = one_way(name, plan, out_dir, backend)
                    got[name].append(f)
                    line.append(f"{name} {f['wall']:.2f} s (the runs got {f['got']:.2f} cores, the rest "
                                f"{f['rest']:.2f})")
                print(f"round {r + 1}, load average {load:.2f}: " + "; ".join(line), flush=True)
    finally:
        for p in spinners:
            p.kill()
            p.wait()
    if "ray" in ways:
        ray.shutdown()
    med = {w: {k: statistics.median(f[k] for f in fs) for k in fs[0]} for w, fs in got.items()}
    base = med["loop"]
    print()
    # each round's loop against the same round's way: the ratios of runs made in the same spell of the machine
    speedup = {w: statistics.median(got["loop"][i]["wall"] / f["wall"] for i, f in enumerate(fs))
               for w, fs in got.items()}
    print("| way | wall s | runs/s | speed-up (wall) | runs/s once running | speed-up once running | cores the runs got | "
          "the rest of the machine (cores) | CPU ms a run | besides, in the workers | in the driver | "
          "first row after (s) | workers' CPU s before their first run |")
    print("|---|" + "---:|" * 12)
    for w, m in med.items():
        print(f"| {w} | {m['wall']:.2f} | {m['rate']:.1f} | {speedup[w]:.2f}x | {m['steady']:.1f} | "
              f"{m['steady'] / base['steady']:.2f}x | "
              f"{m['got']:.2f} | {m['rest']:.2f} | {m['run_ms']:.1f} | {m['besides_ms']:.2f} | {m['driver_ms']:.2f} | "
              f"{m['first']:.2f} | {m['start']:.2f} |")
    # rounds in which the rest of the machine left both cores to the runs, whichever way they were made
    quiet = [i for i in range(args.rounds) if all(got[w][i]["rest"] < QUIET for w in ways)]
    if quiet:
        print(f"{len(quiet)} of {args.rounds} rounds quiet (the rest of the machine under {QUIET} cores in each "
              "way): speed-up (wall) in them, median " + ", ".join(
                  f"{w} {statistics.median(got['loop'][i]['wall'] / got[w][i]['wall'] for i in quiet):.2f}x"
                  for w in ways if w != "loop"))
    else:
        print(f"no round was quiet (the rest of the machine under {QUIET} cores in each way)")
    for w in ways:
        if w == "loop":
            continue
        over = med[w]["besides_ms"] + med[w]["driver_ms"]
        print(f"{w}: CPU besides the runs {over:.2f} ms a run, {over / base['run_ms']:.1%} of a "
              f"{args.duration:g}-s run's {base['run_ms']:.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
