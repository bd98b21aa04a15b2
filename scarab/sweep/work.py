"""What a worker does with a run: run the case, and make its row's status, detail and figures.

This is all a worker process (local or Ray) imports besides the run path: it never
compiles, reads no file, and answers in plain tuples, so a row is the same wherever
the run was made.
"""
from __future__ import annotations

import os
import traceback
from dataclasses import dataclass, replace
from typing import Any, Callable

from ..errors import ScarabError
from ..scenario import Case, run_case
from .table import one_line

PASS, FAIL, ERROR = "pass", "fail", "error"


@dataclass(frozen=True)
class Row:
    """A run's outcome: ``pass``, ``fail`` (an assertion failed) or ``error`` (it could not run to the end).

    ``detail`` says why when it did not pass (the failed assertions, or the error);
    ``values`` are the figures in the job's order (none for an error).
    """

    status: str
    detail: str
    values: tuple[Any, ...] = ()


#: ``runner(case, figures) -> Row``: what a worker calls for each run (tests give one that crashes)
Runner = Callable[[Case, tuple], Row]


def run_row(case: Case, figures: tuple[str, ...]) -> Row:
    """Run one case and judge it; an exception is the row's error, not the worker's end."""
    try:
        result = run_case(case)
    except ScarabError as exc:
        return Row(ERROR, one_line(exc.render()).removeprefix("error: "))
    except Exception as exc:  # a bug of Scarab's on this case: the row says where
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        return Row(ERROR, one_line(f"{type(exc).__name__}: {exc} (at {os.path.basename(frame.filename)}:{frame.lineno}, a bug in Scarab)"))
    detail = "" if result.passed else "; ".join(o.text for o in result.decided)
    return Row(PASS if result.passed else FAIL, one_line(detail), tuple(result.figures.get(f) for f in figures))


def run_task(job, template: int, seed: int | None, runner: Runner = run_row) -> Row:
    """The run of ``job.templates[template]`` with ``seed``."""
    return runner(replace(job.templates[template], seed=seed), job.figures)


__all__ = ["ERROR", "FAIL", "PASS", "Row", "Runner", "run_row", "run_task"]
