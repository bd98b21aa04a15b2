"""Run every benchmark script in bench/ (``make bench``); exit 1 if any fails.

Usage: python bench/run_all.py
"""
from __future__ import annotations

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
# (script, arguments); the other helpers' benches run only where they exist
BENCHES = [
    ("controllers.py", []),
    ("compile_scale.py", ["--importtime"]),
    ("sim_rtf.py", []),
    ("khepera_latency.py", []),
    ("async.py", ["--seconds", "10", "--rounds", "1"]),
    ("nav.py", []),
    ("dashboard.py", []),
    ("reload.py", ["--swaps", "20", "--edits", "5"]),
    ("loc.py", []),
    ("controllers_table.py", ["--rounds", "1"]),
    ("footprint.py", ["--importtime", "bench/importtime_robot_run.txt"]),
    ("sweep.py", ["--rounds", "3"]),
]


def main() -> int:
    failed = []
    for script, args in BENCHES:
        path = os.path.join(HERE, script)
        if not os.path.exists(path):
            print(f"== {script}: not present, skipped", flush=True)
            continue
        print(f"== {script} {' '.join(args)}", flush=True)
        if subprocess.run([sys.executable, path, *args], cwd=os.path.dirname(HERE)).returncode != 0:
            failed.append(script)
    if failed:
        print("failed: " + ", ".join(failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
