"""A sweep's summary: per param combination, its runs, the share that passed, each figure's mean, min and max.

Made from the rows (the table's cells), over every world and seed of the combination;
a run that could not run (an error) has no figures and counts as not passing.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .prepare import SweepPlan
from .table import number, value
from .work import ERROR, FAIL, PASS


@dataclass
class Stats:
    """A figure over the runs that have it: how many, the mean, the least and the most."""

    n: int
    mean: float
    min: float
    max: float


@dataclass
class ComboSummary:
    """One param combination's runs: the values, the counts by status, the figures' stats."""

    values: dict[str, str]
    runs: int = 0
    passed: int = 0
    failed: int = 0
    errors: int = 0
    figures: dict[str, Stats | None] = field(default_factory=dict)

    @property
    def share(self) -> float | None:
        """The share of its runs that passed (None when none is done)."""
        return self.passed / self.runs if self.runs else None


def summarize(plan: SweepPlan, rows: dict[str, list[str]]) -> list[ComboSummary]:
    """One summary per param combination, in the sweep's order, of the rows done so far."""
    n_worlds = len(plan.worlds)
    n_params = len(plan.params)
    first = 1 + n_params + 4  # key, params, world, seed, status, detail: then the figures
    out = [ComboSummary({}) for _ in plan.combos]
    samples: list[dict[str, list[float]]] = [{f: [] for f in plan.job.figures} for _ in plan.combos]
    for run in plan.runs:
        combo = run.template // n_worlds
        out[combo].values = dict(zip(plan.params, run.cells[1:1 + n_params]))
        cells = rows.get(run.key)
        if cells is None:
            continue
        s = out[combo]
        s.runs += 1
        status = cells[first - 2]
        s.passed += status == PASS
        s.failed += status == FAIL
        s.errors += status == ERROR
        for name, text in zip(plan.job.figures, cells[first:]):
            x = number(value(text))
            if x is not None:
                samples[combo][name].append(x)
    for s, got in zip(out, samples):
        s.figures = {name: Stats(len(xs), sum(xs) / len(xs), min(xs), max(xs)) if xs else None
                     for name, xs in got.items()}
    return out


def _num(x: float) -> str:
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return f"{x:.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def render(plan: SweepPlan, summaries: list[ComboSummary]) -> str:
    """The summary as an aligned text table: a line per combination, ``mean (min to max)`` per figure."""
    head = [*plan.params, "runs", "passed", *plan.job.figures]
    lines = [head]
    for s in summaries:
        share = "-" if s.share is None else f"{s.share:.0%}"
        figures = ["-" if st is None else (_num(st.mean) if st.min == st.max else
                                           f"{_num(st.mean)} ({_num(st.min)} to {_num(st.max)})")
                   for st in s.figures.values()]
        lines.append([*s.values.values(), str(s.runs), share, *figures])
    widths = [max(len(row[i]) for row in lines) for i in range(len(head))]
    numeric = [i >= len(plan.params) or all(_is_number(row[i]) for row in lines[1:]) for i in range(len(head))]
    text = []
    for row in lines:
        text.append("  ".join(c.rjust(w) if num else c.ljust(w) for c, w, num in zip(row, widths, numeric)).rstrip())
    return "\n".join(text)


def _is_number(text: str) -> bool:
    return number(value(text)) is not None


__all__ = ["ComboSummary", "Stats", "render", "summarize"]
