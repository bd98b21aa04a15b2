"""A long fuzzing campaign: tests/fuzzing.py's mutants, many more than the test suite runs.

Usage: python bench/fuzz_campaign.py [--seed 1] [--specs 50000] [--newer 10000] [--events 15000]
       [--logs 15000] [--plans 15000] [--cli 500] [--out DIR]

Specs go through the compiler in this process (and, when they compile, run briefly);
``--newer`` more of them are mutants of the specs with async signals, robot constants,
host inputs or bound module inputs only (``fuzzing.newer_forms``);
``--cli`` of them also through ``scarab check`` in a subprocess, which must exit 0 or 1
with no traceback.  Events files, logs and plans go through their readers, then run or
replay.  Every finding (tests/fuzzing.py says what one is) is written to ``--out`` with
its reason; the exit status is 1 when there is any.  docs/limits.md has the figures of a
run.
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import fuzzing  # noqa: E402


def cli_checks(seed: int, count: int, tally: fuzzing.Tally) -> None:
    """Mutated specs through ``scarab check``: exit 0 or 1, never a traceback or exit 70."""
    for _, path, data in fuzzing.spec_mutants(seed, count, fuzzing.shipped_specs() + fuzzing.test_specs()):
        try:
            r = subprocess.run([sys.executable, "-m", "scarab", "check", path], capture_output=True,
                               timeout=fuzzing.SECONDS * 3, cwd=ROOT)
        except subprocess.TimeoutExpired:
            tally.finding("cli", "scarab check did not end", data)
            continue
        err = r.stderr.decode("utf-8", "replace")
        if r.returncode not in (0, 1) or "Traceback" in err or "internal error" in err:
            tally.finding("cli", f"exit {r.returncode}: {err[-300:]}", data)
        tally.outcomes[f"cli: exit {r.returncode}"] += 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--specs", type=int, default=50_000)
    ap.add_argument("--newer", type=int, default=10_000)
    ap.add_argument("--events", type=int, default=15_000)
    ap.add_argument("--logs", type=int, default=15_000)
    ap.add_argument("--plans", type=int, default=15_000)
    ap.add_argument("--cli", type=int, default=500)
    ap.add_argument("--out", default="fuzz-findings")
    args = ap.parse_args()
    print(f"python {platform.python_version()}, {platform.system()}, {os.cpu_count()} cores, seed {args.seed}")
    tally = fuzzing.Tally()
    newer = fuzzing.newer_forms(fuzzing.shipped_specs() + fuzzing.test_specs())
    runs = [("specs", args.specs, lambda n: fuzzing.fuzz_specs(args.seed, n, tally)),
            ("specs of the newer forms", args.newer, lambda n: fuzzing.fuzz_specs(args.seed, n, tally, corpus=newer)),
            ("events files", args.events,
             lambda n: fuzzing.fuzz_files(args.seed, n, tally, "events", fuzzing.events_maker(tally))),
            ("logs", args.logs, lambda n: fuzzing.fuzz_files(args.seed, n, tally, "log", fuzzing.log_maker(tally))),
            ("plans", args.plans,
             lambda n: fuzzing.fuzz_files(args.seed, n, tally, "plan", fuzzing.plan_maker(tally))),
            ("specs through scarab check", args.cli, lambda n: cli_checks(args.seed, n, tally))]
    for what, n, run in runs:
        if n <= 0:
            continue
        before = len(tally.findings)
        t0 = time.perf_counter()
        run(n)
        dt = time.perf_counter() - t0
        print(f"{what}: {n:,} mutants in {dt:.0f} s ({dt / n * 1000:.1f} ms each), "
              f"{len(tally.findings) - before} findings")
    for key, count in sorted(tally.outcomes.items()):
        print(f"  {key}: {count:,}")
    if tally.findings:
        os.makedirs(args.out, exist_ok=True)
        for i, (what, why, data) in enumerate(tally.findings):
            with open(os.path.join(args.out, f"{i:04d}.{what}"), "wb") as fh:
                fh.write(data)
            with open(os.path.join(args.out, f"{i:04d}.why"), "w", encoding="utf-8") as fh:
                fh.write(why + "\n")
        print(f"{len(tally.findings)} findings, written to {args.out}/")
        return 1
    print("no findings")
    return 0


if __name__ == "__main__":
    sys.exit(main())
