"""The README's table of controllers (report 5.3): lines, CPU and memory of a 30 s run, the task done.

Usage: python bench/controllers_table.py [--rounds 3] [--duration 30] [--world worlds/arena.yaml]
                                         [--only NAME,...] [--write README.md]

One row per spec in specs/ that drives a robot and is named by a scenario in
tests/scenarios/.  Per row:

- lines of the spec, counted by bench/loc.py (no blank, comment or doc lines), and of
  the library modules it uses, beside the report's Elm and Pyro's Python (docs/sources.md);
- the CPU time (user + system) and the peak memory (maximum resident set size) of
  ``scarab run PLAN --tcpip`` driving ``scarab sim serve WORLD`` at real time for
  ``--duration`` seconds, measured by ``/usr/bin/time -v`` as the report measured with
  ``ps``; the plan is built beforehand (``scarab build``), as the report's Elm was
  compiled beforehand.  The median of ``--rounds`` interleaved rounds, each round running
  every controller once and an idle controller (reads the IR, stops the motors) as the
  baseline: what the runtime and the link cost alone;
- whether it accomplished its task: its scenarios, run by ``scarab.scenario``.

``--only explorer,explorer2`` measures those rows (and the idle baseline) only, to print.
``--write README.md`` replaces the table between ``<!-- BEGIN controllers table -->``
and ``<!-- END controllers table -->`` (atomically).
"""
from __future__ import annotations

import argparse
import glob
import os
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import loc  # noqa: E402

from scarab.scenario import load_scenario, make_case, run_case  # noqa: E402
from scarab.scenario.case import compile_plan  # noqa: E402

SCARAB = [sys.executable, "-m", "scarab"]
#: the report's Elm and Pyro's Python, lines of code (docs/sources.md, "Pyro's controllers")
REPORT = {
    "simple_wanderer": ("10", "19"),
    "fsm_square": ("19", "31 (+ 27 of dead reckoning in its driver)"),
    "joystick_map": ("8 (+ Map 69, Infrared 42)", "45 (+ map 92, lps 104, gps 110)"),
}
IDLE = "name: idle\noutputs:\n  motors: \"if infrared[0] > 2000 then {left: 1, right: 1} else {left: 0, right: 0}\"\n"
BEGIN, END = "<!-- BEGIN controllers table -->", "<!-- END controllers table -->"


def scenarios_by_spec() -> dict[str, list[str]]:
    """Spec file (absolute) -> the scenario files naming it."""
    out: dict[str, list[str]] = {}
    for path in sorted(glob.glob(os.path.join(ROOT, "tests", "scenarios", "*.yaml"))):
        s = load_scenario(path)
        if s.spec:
            out.setdefault(os.path.abspath(s.file(s.spec)), []).append(path)
    return out


def drives_robot(plan: dict) -> bool:
    return bool(set(plan["inputs"]) & {"infrared", "wheels", "wheels_mm", "light", "speed", "status"}
                or "motors" in plan.get("outputs", {}))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(port: int, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.1)
    raise RuntimeError(f"the simulator server did not listen on port {port}")


def measure(plan_file: str, world: str, duration: float) -> tuple[float, float]:
    """CPU seconds (user + system) and peak resident MB of one real-time run against the server."""
    port = _free_port()
    server = subprocess.Popen(SCARAB + ["sim", "serve", world, "--port", str(port)], cwd=ROOT,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(port)
        run = subprocess.run(["/usr/bin/time", "-v", *SCARAB, "run", plan_file, "--tcpip", f"127.0.0.1:{port}",
                              "--duration", str(duration), "--quiet"], cwd=ROOT, capture_output=True, text=True)
    finally:
        server.terminate()
        server.wait(timeout=20)
    if run.returncode != 0:
        raise RuntimeError(f"scarab run {plan_file} failed:\n{run.stderr}")

    def field(name: str) -> float:
        return float(re.search(rf"{re.escape(name)}: ([0-9.]+)", run.stderr).group(1))
    return field("User time (seconds)") + field("System time (seconds)"), field("Maximum resident set size (kbytes)") / 1024


def task(scenarios: list[str]) -> str:
    """``yes`` when every scenario passes, else ``no`` with the first failing figure."""
    results = [(os.path.basename(p)[:-5], run_case(make_case(load_scenario(p)))) for p in scenarios]
    names = ", ".join(f"`{n}`" for n, _ in results)
    failed = [(n, r) for n, r in results if not r.passed]
    if not failed:
        return f"yes ({names})"
    n, r = failed[0]
    return f"no: `{n}`: {r.decided[0].text}"


def table(rows: list[dict], idle: tuple[float, float], args) -> str:
    head = (f"| controller | Scarab lines | report's Elm | Pyro's Python | CPU s / {args.duration:g} s | "
            "memory MB | task accomplished |\n|---|---:|---:|---:|---:|---:|---|\n")
    body = "".join(f"| `{r['name']}` | {r['lines']} | {r['elm']} | {r['pyro']} | {r['cpu']:.2f} | {r['mb']:.1f} | "
                   f"{r['task']} |\n" for r in rows)
    base = f"| (idle: reads the IR, stops) | | | | {idle[0]:.2f} | {idle[1]:.1f} | |\n"
    return head + body + base


def write_readme(path: str, text: str) -> None:
    with open(path, encoding="utf-8") as fh:
        readme = fh.read()
    if BEGIN not in readme or END not in readme:
        raise SystemExit(f"{path} has no {BEGIN} ... {END} markers")
    start, end = readme.index(BEGIN) + len(BEGIN), readme.index(END)
    with open(path + ".part", "w", encoding="utf-8") as fh:
        fh.write(readme[:start] + "\n" + text + readme[end:])
    os.replace(path + ".part", path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--world", default="worlds/arena.yaml")
    ap.add_argument("--only", metavar="NAMES", help="only these controllers (comma-separated spec names)")
    ap.add_argument("--write", metavar="README", help="replace the table in this file")
    args = ap.parse_args(argv)
    only = set(args.only.split(",")) if args.only else None
    if only is not None and args.write:
        ap.error("--only measures some rows; --write replaces the whole table: give one")
    by_spec = scenarios_by_spec()
    rows, plans = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for spec in sorted(glob.glob(os.path.join(ROOT, "specs", "*.yaml"))):
            plan = compile_plan(spec)
            stem = os.path.basename(spec)[:-5]
            if spec not in by_spec or not drives_robot(plan) or only is not None and stem not in only:
                continue
            plans[stem] = _build(spec, tmp)
            elm, pyro = REPORT.get(stem, ("-", "-"))
            rows.append({"name": stem, "lines": loc.describe(spec), "elm": elm, "pyro": pyro,
                         "task": task(by_spec[spec])})
        idle_spec = os.path.join(tmp, "idle.yaml")
        with open(idle_spec, "w", encoding="utf-8") as fh:
            fh.write(IDLE)
        plans["(idle)"] = _build(idle_spec, tmp)
        samples: dict[str, list[tuple[float, float]]] = {k: [] for k in plans}
        for r in range(args.rounds):
            for name, plan_file in plans.items():  # interleaved: a slow spell hits every controller alike
                samples[name].append(measure(plan_file, args.world, args.duration))
                print(f"# round {r + 1}: {name}: {samples[name][-1][0]:.2f} s CPU, {samples[name][-1][1]:.1f} MB",
                      file=sys.stderr, flush=True)
    for row in rows:
        row["cpu"] = statistics.median(c for c, _ in samples[row["name"]])
        row["mb"] = statistics.median(m for _, m in samples[row["name"]])
    idle = (statistics.median(c for c, _ in samples["(idle)"]), statistics.median(m for _, m in samples["(idle)"]))
    text = table(rows, idle, args)
    print(text, end="")
    if args.write:
        write_readme(args.write, text)
    return 0


def _build(spec: str, tmp: str) -> str:
    out = os.path.join(tmp, os.path.basename(spec)[:-5] + ".plan.json")
    subprocess.run(SCARAB + ["build", spec, "-o", out], cwd=ROOT, check=True, capture_output=True)
    return out


if __name__ == "__main__":
    sys.exit(main())
