"""Compile time against spec size, and `scarab check` start-up time.

Usage: python bench/compile_scale.py [--sizes 250,500,1000,2000] [--repeat 3] [--importtime]

Specs mix chains (each signal reads the one before), wide fan-in (every 10th signal reads
the 10 before it) and forms (a fold and a keep_if every 25 signals).  ``compile_file`` is
timed in this process (best of --repeat); ``python -m scarab check`` in a subprocess
(best of 5), start-up included.
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, ROOT)

from scarab.compiler.api import compile_file  # noqa: E402


def spec_text(n: int) -> str:
    """A spec of ``n`` signals over three inputs."""
    lines = ["name: scale", "inputs:", "  a: Int", "  b: Int", "  c: Float", "signals:"]
    for i in range(n):
        prev = f"s{i - 1}" if i else "a"
        if i % 25 == 24:
            lines += [f"  s{i}:", f"    fold: {prev}", "    init: 0", f"    step: s{i} + {prev} - b"]
        elif i % 25 == 12:
            lines += [f"  s{i}:", f"    keep_if: {prev}", f"    when: {prev} > b"]
        elif i % 10 == 9:
            lines.append(f"  s{i}: " + " + ".join(f"s{j}" for j in range(i - 10, i) if j >= 0))
        elif i % 7 == 3:
            lines.append(f"  s{i}: if c > 0.5 then {prev} * 2 else max({prev}, b) - 1")
        else:
            lines.append(f"  s{i}: {prev} + {i % 5}")
    lines += ["outputs:", f"  total: s{n - 1}", f"  mid: s{n // 2}"]
    return "\n".join(lines) + "\n"


def best(fn, repeat: int) -> float:
    b = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        b = min(b, time.perf_counter() - t0)
    return b


def child_env() -> dict:
    return dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p))


def check_startup(repeat: int = 5) -> float:
    cmd = [sys.executable, "-m", "scarab", "check", "specs/simple_wanderer.yaml"]

    def once():
        subprocess.run(cmd, cwd=ROOT, env=child_env(), check=True, capture_output=True)
    return best(once, repeat)


def import_times(top: int = 12) -> list[tuple[int, str]]:
    """The slowest imports (cumulative microseconds) of `scarab check`, from -X importtime."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "scarab", "check", "specs/simple_wanderer.yaml"],
                          cwd=ROOT, env=child_env(), capture_output=True, text=True)
    rows = []
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _, cum_us, name = line[len("import time:"):].split("|")
        rows.append((int(cum_us), name.rstrip()))
    top_level = [(us, name) for us, name in rows if len(name) - len(name.lstrip()) == 1]
    return sorted(top_level, reverse=True)[:top]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="250,500,1000,2000")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--importtime", action="store_true", help="list the slowest imports of `scarab check`")
    args = ap.parse_args(argv)
    print(f"# compile_scale: best of {args.repeat}; python {platform.python_version()}, {os.cpu_count()} cpus")
    print(f"{'signals':>8} {'compile s':>10} {'us/signal':>10}")
    with tempfile.TemporaryDirectory() as d:
        for n in (int(x) for x in args.sizes.split(",")):
            path = os.path.join(d, f"scale{n}.yaml")
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(spec_text(n))
            compile_file(path)  # a first compile: the parser is built once per process
            s = best(lambda: compile_file(path), args.repeat)
            print(f"{n:>8} {s:>10.3f} {s / n * 1e6:>10.0f}")
    s = check_startup()
    print(f"scarab check specs/simple_wanderer.yaml: {s:.3f} s (subprocess, best of 5)")
    if args.importtime:
        for us, name in import_times():
            print(f"  import {name.strip():30s} {us / 1000:7.1f} ms cumulative")
    return 0


if __name__ == "__main__":
    sys.exit(main())
