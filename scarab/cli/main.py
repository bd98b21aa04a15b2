"""The ``scarab`` command line: check, lint, graph, run, replay, plot, schema, sim, test, calibrate, sweep."""
from __future__ import annotations

import json
import os
import sys
from typing import List, Optional

import typer
from typer.core import TyperCommand

from ..errors import UsageError
from . import calibrate, sweep, test
from .common import parse_params as _params
from .exits import EXIT_FAILED, guarded, reports

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Scarab: robot controllers as declarative, typed, glitch-free dataflow.")


def command(*args, **kwargs):
    """``app.command``, with the errors the command raises reported (``exits.reports``)."""
    return lambda fn: app.command(*args, **kwargs)(reports(fn))


def _err(text: str) -> None:
    typer.echo(text, err=True)


def _compile(path: str, params: dict[str, str]):
    from ..compiler import compile_file

    return compile_file(path, params)


@command()
def check(specs: List[str] = typer.Argument(..., help="spec files"),
          param: Optional[List[str]] = typer.Option(None, "--param", "-p", help="override a param: name=value")):
    """Check specs: exit 0 when all are valid, 1 otherwise."""
    from ..compiler import SpecError, compile_file

    bad = 0
    for path in specs:
        try:
            compile_file(path, _params(param), lint=False)
        except SpecError as exc:
            _err(exc.render())
            bad += 1
    if bad:
        _err(f"{bad} of {len(specs)} spec{'s' if len(specs) != 1 else ''} failed")
        raise typer.Exit(EXIT_FAILED)
    typer.echo(f"ok: {len(specs)} spec{'s' if len(specs) != 1 else ''} checked")


@command()
def lint(specs: List[str] = typer.Argument(..., help="spec files"),
         strict: bool = typer.Option(False, "--strict", help="treat warnings as errors"),
         param: Optional[List[str]] = typer.Option(None, "--param", "-p")):
    """Warn about specs that compile but are probably wrong (codes W001...)."""
    from ..compiler import SpecError, compile_file

    errors = warnings = 0
    for path in specs:
        try:
            plan = compile_file(path, _params(param))
        except SpecError as exc:
            _err(exc.render())
            errors += 1
            continue
        for w in plan.warnings:
            if strict:
                w.severity = "error"
            _err(w.render(plan.sources))
            warnings += 1
    if errors or (strict and warnings):
        raise typer.Exit(EXIT_FAILED)
    typer.echo(f"{warnings} warning{'s' if warnings != 1 else ''}" if warnings else "ok: no warnings")


@command()
def graph(spec: str, fmt: str = typer.Option("mermaid", "--format", "-f", help="mermaid, dot, svg or png"),
          output: Optional[str] = typer.Option(None, "-o", "--output", help="file to write (default: stdout for text)"),
          param: Optional[List[str]] = typer.Option(None, "--param", "-p")):
    """Draw the spec's dependency graph (svg/png need Graphviz's 'dot')."""
    from . import render

    plan = _compile(spec, _params(param))
    if fmt == "mermaid":
        text = render.mermaid(plan.ir)
    elif fmt in ("dot", "svg", "png"):
        text = render.dot(plan.ir)
    else:
        raise UsageError(f"unknown format '{fmt}'; use mermaid, dot, svg or png")
    if fmt in ("svg", "png"):
        if output is None:
            raise UsageError(f"--format {fmt} writes a file: give -o FILE")
        data = render.image(text, fmt)
        with open(output + ".part", "wb") as fh:
            fh.write(data)
        os.replace(output + ".part", output)
        typer.echo(f"wrote {output}")
        return
    if output:
        with open(output + ".part", "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(output + ".part", output)
        typer.echo(f"wrote {output}")
    else:
        typer.echo(text, nl=False)


@command()
def schema(output: Optional[str] = typer.Option(None, "-o", "--output")):
    """Print the JSON Schema of spec files (for editor completion and checking)."""
    from ..compiler.schema import json_schema

    text = json.dumps(json_schema(), indent=2, sort_keys=True) + "\n"
    if output:
        with open(output, "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        typer.echo(text, nl=False)


@command()
def build(spec: str, output: str = typer.Option(..., "-o", "--output", help="plan file to write (.plan.json)"),
          param: Optional[List[str]] = typer.Option(None, "--param", "-p")):
    """Compile a spec to a plan file; 'scarab run PLAN' then starts without the compiler."""
    plan = _compile(spec, _params(param))
    with open(output + ".part", "w", encoding="utf-8") as fh:
        fh.write(plan.to_json() + "\n")
    os.replace(output + ".part", output)
    typer.echo(f"wrote {output}")


class _RunCommand(TyperCommand):
    """``scarab run``, whose help ends with the robot options (``khepera.options``), made when asked for."""

    @property
    def epilog(self) -> str:
        from ..khepera.options import help_text

        return "\b\n" + help_text()  # \b: printed as it is, lines and all

    @epilog.setter
    def epilog(self, value) -> None:
        pass


@command(cls=_RunCommand, context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
def run(ctx: typer.Context,
        spec: str = typer.Argument(..., help="a spec (.yaml) or a compiled plan (.plan.json)"),
        inputs: Optional[str] = typer.Option(None, "--inputs", "-i", help="scripted input events (JSON lines)"),
        sim: Optional[str] = typer.Option(None, "--sim", help="run in the built-in simulator with this world"),
        seed: Optional[int] = typer.Option(None, "--seed", help="simulator noise seed (default: the world's)"),
        duration: Optional[float] = typer.Option(None, "--duration", "-d", help="stop after this many seconds"),
        speed: Optional[float] = typer.Option(None, "--speed", help="run on the wall clock at this speed (1 = real time)"),
        record: Optional[str] = typer.Option(None, "--record", help="record the run to this log (*.mcap: MCAP for Foxglove; else JSON lines)"),
        record_signals: Optional[str] = typer.Option(None, "--record-signals", metavar="NAMES",
                                                     help="signals to record too: a,b,c, all or none (default: position, obstacles... when the plan has them)"),
        param: Optional[List[str]] = typer.Option(None, "--param", "-p", help="override a param: name=value"),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="do not print output events"),
        dashboard: bool = typer.Option(False, "--dashboard",
                                       help="serve a live page of the run (keys, clicks, stop); "
                                            "runs on the wall clock, so --sim implies --speed 1 unless a speed is given"),
        dashboard_port: int = typer.Option(8765, "--dashboard-port", min=0, max=65535,
                                           help="the dashboard's port (0: a free one; the address is printed)"),
        dashboard_host: str = typer.Option("127.0.0.1", "--dashboard-host",
                                           help="the address to serve on; any other than loopback needs the token "
                                                "in the printed address"),
        watch: bool = typer.Option(False, "--watch", "-w",
                                   help="compile the spec again when it or a module it uses is saved, and swap "
                                        "plans while it runs, keeping what is unchanged (docs/reload.md)"),
        events: bool = typer.Option(False, "--events", help="print every output event (on a robot: only changed values by default)"),
        no_cache: bool = typer.Option(False, "--no-cache", help="compile the spec even if the plan cache has it, and do not store it"),
        realtime: bool = typer.Option(False, "--realtime",
                                      help="run the controller at real-time priority (SCHED_FIFO; root or rtprio) "
                                           "and spend each wait's last 2 ms awake: reactions on time on a busy machine")):
    """Run a controller: on scripted inputs, in the simulator, or on a robot (--serial/--tcpip)."""
    # the options' names are RunOptions' fields; launch.py's fast path reads them (run_table.py)
    from .common import run_options
    from .runner import run_spec

    opts = run_options(spec, ctx.args, inputs=inputs, sim=sim, seed=seed, duration=duration, speed=speed,
                       record=record, record_signals=record_signals, param=param, quiet=quiet,
                       dashboard=dashboard, dashboard_port=dashboard_port, dashboard_host=dashboard_host,
                       watch=watch, events=events, no_cache=no_cache, realtime=realtime)
    raise typer.Exit(run_spec(opts))


@command()
def cache(action: Optional[str] = typer.Argument(None, help="clear: remove every cached plan")):
    """Show where the plan cache is and how big; 'scarab cache clear' empties it."""
    from .cache import PlanCache

    plans = PlanCache()
    if action is None:
        n, size = plans.size()
        typer.echo(f"plan cache: {plans.directory} ({n} plan{'s' if n != 1 else ''}, {size / 1024:.1f} kB)")
    elif action == "clear":
        try:
            n = plans.clear()
        except OSError as exc:
            _err(f"error: cannot clear the plan cache {plans.directory}: {exc.strerror}: {exc.filename}")
            raise typer.Exit(EXIT_FAILED)
        typer.echo(f"removed {n} plan{'s' if n != 1 else ''} from {plans.directory}")
    else:
        raise UsageError(f"unknown cache action {action!r}", "scarab cache shows the cache; scarab cache clear empties it")


@command()
def replay(log: str, check_outputs: bool = typer.Option(False, "--check", help="compare with the recorded outputs"),
           quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Replay a recorded run: the same inputs at the same times give the same outputs."""
    from .runner import replay_log

    raise typer.Exit(replay_log(log, check_outputs, quiet))


@command()
def plot(log: str = typer.Argument(..., help="a run's log, or a sweep's results (.csv, .parquet)"),
         output: str = typer.Option("run.png", "-o", "--output", help="picture to write (.png, .svg, .pdf)"),
         size: Optional[str] = typer.Option(None, "--size", help="width x height in pixels (default: 1000 wide, as "
                                                                  "tall as the map; a sweep's results: 900x500)"),
         graph: bool = typer.Option(False, "--graph", help="draw the controller's graph under the map (needs Graphviz)"),
         figure: Optional[str] = typer.Option(None, "--figure", metavar="NAME",
                                              help="a sweep's results: draw this figure's mean (default: the share passing)")):
    """Draw a recorded run (the map, the paths, contacts), or a sweep's results (docs/sweeps.md)."""
    if log.endswith((".csv", ".parquet")):
        if graph:
            raise UsageError("--graph draws a run's controller under its map: a sweep's results have no map")
        from .sweep_plot import plot_results

        notes = plot_results(log, output, size, figure)
    else:
        if figure is not None:
            raise UsageError(f"--figure is for a sweep's results (.csv, .parquet), not a run's log ({log})")
        from .plot import plot_log

        notes = plot_log(log, output, size, graph)
    for note in notes:
        _err(f"note: {note}")
    typer.echo(f"wrote {output}")


def _mount_sim() -> None:
    # the simulator's commands load pymunk: only `scarab sim` and the help need them
    if len(sys.argv) > 1 and sys.argv[1] not in ("sim", "--help", "-h") and os.path.basename(sys.argv[0]) in ("scarab", "__main__.py"):
        return
    try:
        from .sim import app as sim_app
    except ImportError:
        return
    app.add_typer(sim_app, name="sim", help="The built-in simulator (serve a world over TCP)")


_mount_sim()
test.mount(command)  # scarab test: scenarios (docs/scenarios.md), in a module of its own
calibrate.mount(command)  # scarab calibrate: the IR calibrator (docs/calibration.md)
sweep.mount(command)  # scarab sweep: many runs across params, worlds, seeds (docs/sweeps.md)


def main() -> None:
    """The full command line's entry point (``launch.main`` runs ``scarab run`` without it)."""
    guarded(app)
