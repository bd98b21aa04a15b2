"""``scarab sweep SWEEP.yaml``: many runs across params, worlds and seeds; a row per run; a summary.

The sweep itself is ``scarab.sweep``; this module picks the backend (worker processes,
or Ray with ``--ray``), shows the progress bar on a terminal, prints the errors of
runs that could not run and the summary per param combination, and sets the exit
code: 0 when every run passed, 1 when one failed (or the file is wrong), 130 when
interrupted (the finished runs are kept: ``--resume`` goes on).
"""
from __future__ import annotations

import os
import sys
import time
from typing import Optional

import typer

from ..errors import UsageError


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class _Bar:
    """Runs done, runs per second and time left, below the printed lines; only on a terminal."""

    def __init__(self) -> None:
        self.progress = None
        self.failed = 0

    def start(self, todo: int, before: int) -> None:
        if not sys.stdout.isatty() or todo == 0:
            return
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, \
            TimeRemainingColumn
        from rich.text import Text

        class Rate(ProgressColumn):
            def render(self, task) -> Text:
                speed = task.finished_speed or task.speed
                return Text(f"{speed:.1f} runs/s" if speed else "- runs/s")

        self.progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TextColumn("runs"), Rate(), TextColumn("{task.fields[failed]} not passed"),
                                 TimeRemainingColumn(), transient=True)
        label = "sweep" + (f" ({before} done before)" if before else "")
        self.task = self.progress.add_task(label, total=todo, failed=0)
        self.progress.start()

    def print(self, text: str) -> None:
        if self.progress is not None:
            self.progress.console.print(text, markup=False, highlight=False, soft_wrap=True)
        else:
            print(text, flush=True)

    def advance(self, passed: bool) -> None:
        self.failed += not passed
        if self.progress is not None:
            self.progress.update(self.task, advance=1, failed=self.failed)

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None


def _backend(jobs: int | None, ray: str | None):
    from ..sweep import LocalBackend, RayBackend

    if ray is not None:
        if not ray.strip():
            raise UsageError("--ray takes auto (a Ray on this machine) or a cluster's address (host:6379, ray://host:10001)")
        from ..sweep.cluster import import_ray

        import_ray()  # the usage error now, before anything runs
        return RayBackend(ray.strip(), jobs)
    return LocalBackend(jobs or _cores())


def _shape(plan) -> str:
    """``3 combinations x 2 worlds x 10 seeds``, the parts there are several of."""
    n_combos, n_worlds = len(plan.combos), len(plan.worlds)
    n_seeds = len(plan.runs) // (n_combos * n_worlds)
    parts = [(n_combos, "param combination"), (n_worlds, "world"), (n_seeds, "seed")]
    return " x ".join(f"{n} {what}{'s' if n != 1 else ''}" for n, what in parts)


def sweep(file: str = typer.Argument(..., help="a sweep file (.yaml): a spec or scenario, params, worlds, seeds"),
          output: Optional[str] = typer.Option(None, "-o", "--output", metavar="RESULTS.csv",
                                               help="the results table, a row per run (default: NAME.csv here)"),
          resume: bool = typer.Option(False, "--resume", help="go on with the results table: make only the runs it lacks"),
          jobs: Optional[int] = typer.Option(None, "--jobs", "-j", min=1,
                                             help="worker processes (default: the cores); with --ray, actors "
                                                  "(default: the cluster's CPUs)"),
          ray: Optional[str] = typer.Option(None, "--ray", metavar="auto|ADDRESS",
                                            help="run on Ray: auto starts one on this machine; else a cluster's "
                                                 "address (needs Ray installed: the ray extra)")):
    """Run a controller many times across params, worlds and seeds: a row per run, a summary per combination."""
    bar = _Bar()
    try:
        backend = _backend(jobs, ray)
        from ..sweep import load_sweep, prepare, render, run_sweep, summarize

        plan = prepare(load_sweep(file))
        path = output or f"{plan.label}.csv"
        if not path.endswith(".csv"):
            raise UsageError(f"-o {path}: the results are a CSV table: name it .csv (a Parquet copy goes beside it)")
        if os.path.exists(path) and not resume:
            raise UsageError(f"{path} exists", "--resume goes on with the runs it lacks; -o names another file; "
                             "delete it to start again")
        print(f"sweep {plan.label}: {len(plan.runs)} runs ({_shape(plan)}), {plan.job.templates[0].duration:g} s each, "
              f"on {backend.description}; results: {path}", flush=True)
        started = time.perf_counter()

        def on_start(total: int, before: int) -> None:
            if before:
                print(f"resumed: {before} runs done before, {total - before} to make", flush=True)
            bar.start(total - before, before)

        def on_row(run, row) -> None:
            bar.advance(row.status == "pass")
            if row.status == "error":
                bar.print(f"ERROR {run.key}: {row.detail}")

        outcome = run_sweep(plan, path, backend, resume=resume, on_start=on_start, on_row=on_row)
    except KeyboardInterrupt:  # before the runs began (while compiling, starting Ray)
        bar.close()
        print("interrupted", file=sys.stderr)
        raise typer.Exit(130)
    finally:
        bar.close()
    wall = time.perf_counter() - started
    for note in outcome.notes:
        print(f"note: {note}", file=sys.stderr)
    print(render(plan, summarize(plan, outcome.rows)))
    done = len(outcome.rows)
    rate = f" ({outcome.ran / wall:.1f} runs/s)" if outcome.ran and wall > 0 else ""
    counts = [f"{outcome.count('pass')} passed", f"{outcome.count('fail')} failed"] + (
        [f"{outcome.count('error')} with errors"] if outcome.count("error") else [])
    print(f"{done} of {outcome.total} runs: {', '.join(counts)}; {outcome.ran} made in {wall:.1f} s{rate}; "
          f"results: {path}" + (f" and {outcome.parquet}" if outcome.parquet else ""))
    if outcome.interrupted:
        print(f"interrupted: {done} of {outcome.total} runs done; scarab sweep {file} -o {path} --resume goes on",
              file=sys.stderr)
        raise typer.Exit(130)
    if not outcome.all_passed:
        raise typer.Exit(1)


def mount(command) -> None:
    """Add ``scarab sweep`` to the command line (``command`` is main's decorator)."""
    command(name="sweep")(sweep)
