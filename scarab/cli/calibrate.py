"""``scarab calibrate``: run the IR calibrator, fit its pairs, print the fits and the options to use.

The calibrator is a spec (``specs/ir_calibration.yaml``, report 4.4): it outputs a
``pair`` (``{distance, infrared}``) every 300 ms while it backs away from a wall, and
``done`` when it has gone far enough, which ends the run here.  It runs in the built-in
simulator (``--sim WORLD``) or on a robot (the robot options of ``scarab run``).  The
fit is ``scarab.robots.irfit``; this module runs the spec and writes the report.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import List, Optional

import typer

from ..errors import ScarabError, UsageError

DEFAULT_SPEC = "specs/ir_calibration.yaml"


class CalibrationError(ScarabError):
    """The run gave nothing to fit (no pairs, no sensor that saw the wall): exit code 1."""

    def __init__(self, message: str, hint: str) -> None:
        super().__init__(message)
        self.hint = hint

    def render(self) -> str:
        return f"error: {self}\n  hint: {self.hint}"


@dataclass
class Collected:
    """What the calibrator's run gave: ``(distance, readings)`` pairs, and whether it finished."""

    samples: list = field(default_factory=list)
    done: bool = False
    t_end: float = 0.0
    engine: object = None

    def __call__(self, t: float, name: str, value) -> None:
        if name == "pair":
            self.samples.append((float(value["distance"]), list(value["infrared"])))
        elif name == "done" and value is True:
            self.done = True
            self.engine.request_stop("calibrated")


def parse_sensors(text: str, count: int) -> list[int]:
    """``--sensors 2,3`` as sensor numbers.

    Raises:
        UsageError: a word that is not a sensor number 0..count-1.
    """
    out: list[int] = []
    for word in (w.strip() for w in text.split(",")):
        if not word.isdigit() or int(word) >= count:
            raise UsageError(f"--sensors: {word!r} is not a sensor number (0 to {count - 1})",
                             "give sensor numbers with commas: --sensors 2,3")
        if int(word) not in out:
            out.append(int(word))
    return out


def _plan(spec: str, params: dict[str, str], cache: bool) -> dict:
    import os

    from .runner import load_plan

    if not os.path.exists(spec):
        raise UsageError(f"no such spec: {spec}",
                         f"run from Scarab's directory (it has {DEFAULT_SPEC}), or give --spec PATH")
    plan, _ = load_plan(spec, params, cache=cache)
    missing = [o for o in ("pair", "done") if o not in plan.get("outputs", {})]
    if missing or plan.get("robots", [""]) != [""]:
        raise UsageError(f"{spec} is not a calibrator: it needs the outputs pair and done, and one unnamed robot",
                         f"see {DEFAULT_SPEC}")
    return plan


def _start_distance(plan: dict, params: dict[str, str]) -> str:
    if "start" in params:
        return params["start"]
    for p in plan.get("params", []):
        if p["name"] == "start" and p["expr"][0] == "lit":
            return f"{p['expr'][1]:g}"
    return "the spec's start"


def collect(spec: str, params: dict[str, str], sim: str | None, seed: int | None, speed: float | None,
            duration: float, robot_args: list[str], cache: bool = True) -> tuple[Collected, int]:
    """Run the calibrator until it is done (or ``duration`` s); what it gave, and the exit code.

    Raises:
        ScarabError: the spec, the world or a robot option is wrong (nothing moved yet).
    """
    from ..runtime.clock import VirtualClock, WallClock
    from ..runtime.engine import Engine
    from ..runtime.program import Program
    from .robotrun import robot_setup
    from .runner import on_wall_clock

    plan = _plan(spec, params, cache)
    if not sim and not robot_args:
        raise UsageError("scarab calibrate needs a robot or a world",
                         "give --sim worlds/calibration.yaml, or a robot (--serial PORT / --tcpip HOST:PORT)")
    links, constants, _ = robot_setup(robot_args, plan, sim=bool(sim), scripted=False)  # the calibrator writes no map
    sources = list(links)
    if sim:
        from .simrun import make_sim

        sources = make_sim(sim, plan, seed).sources + sources
    program = Program(plan, constants=constants)
    got = Collected()
    clock = WallClock(speed or 1.0) if on_wall_clock(speed, sources) else VirtualClock()
    engine = got.engine = Engine(program, sources, clock, [got],
                                 on_warning=lambda s, m: _err(f"warning: {s}: {m}"))

    def on_fault(f) -> None:
        _err(f"{f.location}: runtime error in '{f.node}' at t={f.t:.3f}s: {f.message}")
        engine.fault(f)
        engine.request_stop("runtime error")

    program.on_fault = on_fault
    if links:
        _err(f"Put the robot facing a wall squarely, its front sensors {_start_distance(plan, params)} mm "
             "from it. It will back away slowly.")
        if sys.stdin.isatty():
            print("Press Enter to start (Ctrl-C to give up) ", end="", file=sys.stderr, flush=True)
            try:
                answered = sys.stdin.readline()
            except KeyboardInterrupt:
                answered = ""
            if not answered:  # Ctrl-C or the end of input; the link is not open yet: nothing moved
                _err("\ngiven up: nothing moved")
                return got, 130
    try:
        summary = engine.run(duration)
    except KeyboardInterrupt:
        _err("interrupted: motors stopped")
        return got, 130
    except SystemExit as exc:
        _err("terminated: motors stopped")
        return got, exc.code if isinstance(exc.code, int) else 1
    except OSError as exc:  # a robot link that cannot be opened
        _err(f"error: {exc}")
        return got, 1
    got.t_end = summary.t_end
    return got, 1 if summary.faults else 0


def report(got: Collected, sensors: list[int], tolerance: float, max_reading: int,
           max_dist: float | None = None) -> list[str]:
    """The report's lines: the run, each sensor's fits and errors, and the options to use.

    Raises:
        CalibrationError: no pairs, or no sensor could be fitted.
    """
    from ..robots.irfit import FitError, calibrate, number

    if not got.samples:
        raise CalibrationError(f"the run recorded no pairs (it ended at {got.t_end:.1f} s)",
                               "the calibrator records a pair every 300 ms: give it time (--duration) "
                               "and check that the robot answers")
    if max_dist is not None and all(d > max_dist for d, _ in got.samples):
        raise CalibrationError(f"no pair was recorded within {max_dist:g} mm (--max-dist)",
                               f"the nearest was at {min(d for d, _ in got.samples):.1f} mm: "
                               "give a --max-dist beyond it")
    try:
        cal = calibrate(got.samples, sensors, max_reading, tolerance, max_dist)
    except FitError as exc:
        raise CalibrationError(str(exc), "face the wall with the sensors to fit (--sensors), "
                                         "nearer than they can see") from None
    ds = [d for d, _ in got.samples]
    lines = [f"{len(got.samples)} pairs in {got.t_end:.1f} s, distances {ds[0]:.1f} to {ds[-1]:.1f} mm"
             + (f"; fitted up to {max_dist:g} mm" if max_dist is not None else "")]

    def fits(s) -> None:
        best = s.best
        for f in (s.lin, s.exp):
            if f is None:
                continue
            sign = "-" if f.b < 0 else "+"
            curve = (f"d = {number(f.a)} {sign} {number(abs(f.b))} r" if f.kind == "lin"
                     else f"d = {number(f.a)} e^({number(f.b)} r)")
            mark = "  (better)" if f is best and s.exp is not None else ""
            lines.append(f"  {'linear' if f.kind == 'lin' else 'exponential':<13}{curve:<30}"
                         f"RMS {f.rms:.2f} mm, max {f.max_error:.2f} mm{mark}")

    for s in cal.sensors:
        if s.problem is not None:
            lines.append(f"sensor {s.sensor}: {s.problem}; not fitted")
            continue
        rs = [r for _, r in s.pairs]
        sd = [d for d, _ in s.pairs]
        lines.append(f"sensor {s.sensor}: {len(s.pairs)} pairs, readings {max(rs):g} to {min(rs):g} "
                     f"at {min(sd):.1f} to {max(sd):.1f} mm")
        fits(s)
    if len(cal.fitted) > 1:
        lines.append(f"sensors {', '.join(str(s.sensor) for s in cal.fitted)} together: {len(cal.together.pairs)} pairs")
        fits(cal.together)
        lines.append("one fit does for them all" if cal.common else
                     f"the sensors differ (the common fit is more than {tolerance:g} mm RMS worse for one): "
                     "each gets its own")
    lines.append("options: " + " ".join(cal.options()))
    return lines


def calibrate_command(
        ctx: typer.Context,
        sim: Optional[str] = typer.Option(None, "--sim", help="calibrate in the built-in simulator, in this world"),
        spec: str = typer.Option(DEFAULT_SPEC, "--spec", help="the calibrator spec"),
        sensors: str = typer.Option("2,3", "--sensors", help="the sensors to fit, with commas (those facing the wall)"),
        tolerance: float = typer.Option(1.0, "--tolerance", min=0,
                                        help="mm RMS a common fit may lose on a sensor before each gets its own"),
        max_dist: Optional[float] = typer.Option(None, "--max-dist", min=0,
                                                 help="fit only the pairs up to this distance (mm): the range the fit is trusted over"),
        duration: float = typer.Option(60.0, "--duration", "-d", min=0, help="stop after this many seconds at most"),
        seed: Optional[int] = typer.Option(None, "--seed", help="simulator noise seed (default: the world's)"),
        speed: Optional[float] = typer.Option(None, "--speed", help="run on the wall clock at this speed (1 = real time)"),
        param: Optional[List[str]] = typer.Option(None, "--param", "-p",
                                                  help="set a param of the spec: start=5 (mm), travel=100, speed=1"),
        no_cache: bool = typer.Option(False, "--no-cache", help="compile the spec even if the plan cache has it")):
    """Calibrate the IR sensors: back away from a wall, fit reading -> distance, print the options."""
    from .. import robots
    from .common import parse_params

    model = robots.get()
    chosen = parse_sensors(sensors, model.sensors)
    got, code = collect(spec, parse_params(param), sim, seed, speed, duration, list(ctx.args), cache=not no_cache)
    if code:
        raise typer.Exit(code)
    if not got.done and got.samples:
        _err(f"warning: the calibrator had not finished when the run ended at {got.t_end:.1f} s "
             "(--duration); fitting the pairs it recorded")
    for line in report(got, chosen, tolerance, model.ir_response.max_reading, max_dist):
        typer.echo(line)


def _err(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def mount(command) -> None:
    """Add ``scarab calibrate`` to the command line (``command`` is main's decorator)."""
    command(name="calibrate", context_settings={"allow_extra_args": True, "ignore_unknown_options": True})(
        calibrate_command)
