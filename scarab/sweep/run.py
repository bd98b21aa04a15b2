"""Run a prepared sweep on a backend, a row written to the results as each run finishes.

``run_sweep(plan, path, backend)`` opens the results (``--resume``: the rows already
there are kept and their runs not made again), hands the other runs to the backend,
and appends each row as it comes, durable before the next.  Ctrl-C stops the backend's
workers, and what finished is kept: the outcome says it was interrupted.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .prepare import Run, SweepPlan
from .table import STATUS, Journal, TableError, cell, read_rows, write_parquet
from .work import PASS, Row


@dataclass
class SweepOutcome:
    """What a sweep did: its rows (the ones from before included), how many it ran now, and notes."""

    path: str
    total: int
    before: int
    rows: dict[str, list[str]]
    ran: int = 0
    interrupted: bool = False
    notes: list[str] = field(default_factory=list)
    parquet: str | None = None
    #: where a row's status is among its cells
    status_at: int = 0

    def count(self, status: str) -> int:
        """How many of the sweep's rows have this status (``pass``, ``fail``, ``error``)."""
        return sum(1 for cells in self.rows.values() if cells[self.status_at] == status)

    @property
    def all_passed(self) -> bool:
        """Every run of the sweep is done and passed."""
        return len(self.rows) == self.total and self.count(PASS) == self.total


def run_sweep(plan: SweepPlan, path: str, backend, resume: bool = False,
              on_start: Callable[[int, int], None] | None = None,
              on_row: Callable[[Run, Row], None] | None = None) -> SweepOutcome:
    """Run the sweep's runs that ``path`` lacks on ``backend``, appending a row for each.

    Args:
        on_start: ``(total, done_before)`` once the results are open.
        on_row: ``(run, row)`` after each row is written.

    Raises:
        TableError: ``path`` exists and ``resume`` is not asked, or it holds other runs.
    """
    columns = plan.columns
    journal, opened = Journal.open(path, columns, resume)
    try:
        by_key = {run.key: run for run in plan.runs}
        stale = [r.key for r in plan.runs if r.key in opened.rows and opened.rows[r.key][-1] != r.digest]
        if stale:
            raise TableError(f"{path}: {len(stale)} of its rows were made by other runs than this sweep's of the "
                             f"same key (first: {stale[0]}): the spec, a world, the duration, the assertions or the "
                             "figures changed, or the sweep was started from another directory",
                             "-o names another file; delete it to start again")
        rows = {k: cells for k, cells in opened.rows.items() if k in by_key}
        outcome = SweepOutcome(path, len(plan.runs), len(rows), rows, status_at=columns.index(STATUS))
        if opened.torn:
            outcome.notes.append(f"{path}: its last line was cut short (a row being written when the sweep "
                                 "stopped): dropped, its run is made again")
        other = len(opened.rows) - len(rows)
        if other:
            outcome.notes.append(f"{path}: {other} row{'s' if other != 1 else ''} of runs that are not in this "
                                 "sweep (fewer params or seeds?) are kept in the file and left out here")
        if on_start is not None:
            on_start(outcome.total, outcome.before)
        blank = [""] * len(plan.job.figures)

        def done(index: int, row: Row) -> None:
            run = plan.runs[index]
            values = [cell(v) for v in row.values] if row.values else blank
            cells = [*run.cells, row.status, row.detail, *values, run.digest]
            journal.append(cells)
            rows[run.key] = cells
            outcome.ran += 1
            if on_row is not None:
                on_row(run, row)

        tasks = [(i, run.template, run.seed) for i, run in enumerate(plan.runs) if run.key not in rows]
        try:
            if tasks:
                backend.run(plan.job, tasks, done)
        except KeyboardInterrupt:
            outcome.interrupted = True
    finally:
        journal.close()
    if outcome.interrupted:  # Ctrl-C may have come between a row's write and its count: the file says
        written = read_rows(path, columns).rows
        outcome.rows = {k: cells for k, cells in written.items() if k in by_key}
        outcome.ran = len(outcome.rows) - outcome.before
    outcome.parquet = write_parquet(path)
    return outcome


__all__ = ["SweepOutcome", "run_sweep"]
