"""``scarab plot RESULTS.csv``: a picture of a sweep's results (matplotlib, no display needed).

What is drawn is the share of runs that passed, or with ``--figure NAME`` the mean of
that figure, over the seeds: a line per world over one param (the figure's least and
most as a band, and a line over all the worlds), a heatmap over two params (over all
worlds; more params are averaged over, and the title says so), bars per world when
the sweep has no params.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import UsageError
from ..sweep.table import STATUS, WORLD, Table, number, read_table
from .plot import TRUE_COLORS, PlotError, _matplotlib, output_format, parse_size, save_figure

#: the colours of the worlds' lines (the run plot's, then more)
WORLD_COLORS = TRUE_COLORS + ("#d62728", "#2ca02c", "#e07b00", "#555555")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
#: the picture's size in pixels without ``--size``: wide enough for ten values and the legend beside them
SIZE = (900, 500)


def _quantity(table: Table, figure: str | None):
    """``q(row)``: 1 or 0 for passing, or the figure's number (None: not counted), and its words."""
    if figure is None:
        return (lambda r: 1.0 if r[STATUS] == "pass" else 0.0), "share of runs passing"
    if figure not in table.figures:
        from ..compiler.diagnostics import did_you_mean

        hint = did_you_mean(figure, table.figures)
        raise UsageError(f"--figure {figure}: the results have no such figure"
                         + (f": {hint}" if hint else ""), f"their figures: {', '.join(table.figures)}")
    return (lambda r: number(r[figure])), figure


def _axis(table: Table, param: str) -> list:
    """A param's values in order: numbers sorted, anything else as first seen."""
    seen = list(dict.fromkeys(r[param] for r in table.rows))
    if all(number(v) is not None for v in seen):
        return sorted(seen, key=float)
    return seen


def _groups(table: Table, q, keys) -> dict:
    """The quantity's values per group (``keys(row)``), runs without one left out."""
    out: dict = {}
    for r in table.rows:
        x = q(r)
        if x is not None:
            out.setdefault(keys(r), []).append(x)
    return out


def _mean(xs) -> float:
    return sum(xs) / len(xs) if xs else math.nan


def _fmt(x: float, share: bool) -> str:
    if math.isnan(x):
        return ""
    if share:
        return f"{x:.0%}"
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _line(ax, table: Table, param: str, q, what: str, share: bool) -> None:
    xs = _axis(table, param)
    numeric = all(number(v) is not None for v in xs)
    pos = [float(v) for v in xs] if numeric else list(range(len(xs)))
    worlds = list(dict.fromkeys(r[WORLD] for r in table.rows))
    per = _groups(table, q, lambda r: (r[WORLD], r[param]))
    for k, world in enumerate(worlds):
        vals = [per.get((world, v), []) for v in xs]
        color = WORLD_COLORS[k % len(WORLD_COLORS)]
        # a marker of its own per world: where the lines lie on each other (all passing), each still shows
        ax.plot(pos, [_mean(v) for v in vals], marker=MARKERS[k % len(MARKERS)], markersize=6, color=color,
                linewidth=1.5, markerfacecolor="none", label=world or "runs")
        if not share and any(len(v) > 1 for v in vals):
            ax.fill_between(pos, [min(v) if v else math.nan for v in vals], [max(v) if v else math.nan for v in vals],
                            color=color, alpha=0.12, linewidth=0)
    if len(worlds) > 1:
        every = _groups(table, q, lambda r: r[param])
        # wide, light and under the worlds' lines, so that their markers show on it
        ax.plot(pos, [_mean(every.get(v, [])) for v in xs], color="black", linewidth=6, alpha=0.25,
                solid_capstyle="round", label="all worlds", zorder=1)
    if not numeric or len(xs) <= 15:
        ax.set_xticks(pos, [str(v) for v in xs])
    ax.set_xlabel(param)
    ax.set_ylabel(what + ("" if share else " (mean; band: least to most)"))
    if share:
        ax.set_ylim(-0.03, 1.03)
        ax.yaxis.set_major_formatter(lambda y, _: f"{y:.0%}")
    ax.grid(True, color="#dddddd", linewidth=0.6)
    ax.set_axisbelow(True)
    ax.legend(fontsize=9, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))


def _heatmap(fig, ax, table: Table, px: str, py: str, q, what: str, share: bool) -> None:
    xs, ys = _axis(table, px), _axis(table, py)
    per = _groups(table, q, lambda r: (r[px], r[py]))
    grid = [[_mean(per.get((x, y), [])) for x in xs] for y in ys]
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap="RdYlGn" if share else "viridis",
                      vmin=0 if share else None, vmax=1 if share else None)
    ax.set_xticks(range(len(xs)), [str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [str(v) for v in ys])
    ax.set_xlabel(px)
    ax.set_ylabel(py)
    finite = [v for row in grid for v in row if not math.isnan(v)]
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    for i, row in enumerate(grid):
        for j, v in enumerate(row):
            if math.isnan(v):
                continue
            t = (v - (0 if share else lo)) / ((1 if share else hi) - (0 if share else lo) or 1)
            dark = (t < 0.25 or t > 0.75) if share else t < 0.5  # the colour under the number
            ax.text(j, i, _fmt(v, share), ha="center", va="center", fontsize=10, color="white" if dark else "black")
    bar = fig.colorbar(image, ax=ax)
    bar.set_label(what)
    if share:
        bar.ax.yaxis.set_major_formatter(lambda y, _: f"{y:.0%}")


def _bars(ax, table: Table, q, what: str, share: bool) -> None:
    worlds = list(dict.fromkeys(r[WORLD] for r in table.rows))
    per = _groups(table, q, lambda r: r[WORLD])
    means = [_mean(per.get(w, [])) for w in worlds]
    ax.bar(range(len(worlds)), means, color=[WORLD_COLORS[k % len(WORLD_COLORS)] for k in range(len(worlds))])
    ax.set_xticks(range(len(worlds)), [w or "runs" for w in worlds])
    for k, m in enumerate(means):
        ax.text(k, m, _fmt(m, share), ha="center", va="bottom", fontsize=9)
    ax.set_ylabel(what)
    if share:
        ax.set_ylim(0, 1.08)
        ax.yaxis.set_major_formatter(lambda y, _: f"{y:.0%}")


def figure(table: Table, size: tuple[int, int], figure_name: str | None):
    """The picture of a results table as a matplotlib Figure, and its notes."""
    Figure = _matplotlib()
    if not table.rows:
        raise PlotError(f"{table.path}: no runs yet: nothing to draw")
    q, what = _quantity(table, figure_name)
    share = figure_name is None
    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    params = [p for p in table.params if len({r[p] for r in table.rows}) > 1] or table.params[:1]
    worlds = len({r[WORLD] for r in table.rows})
    seeds = len({r["seed"] for r in table.rows})
    notes = []
    over = f"{seeds} seed{'s' if seeds != 1 else ''}"
    if len(params) >= 2:
        if len(params) > 2:
            notes.append(f"the heatmap is over {params[0]} and {params[1]}; it averages over "
                         + ", ".join(params[2:]))
        _heatmap(fig, ax, table, params[0], params[1], q, what, share)
        over = f"{worlds} world{'s' if worlds != 1 else ''} x {over}" + (
            f", averaged over {', '.join(params[2:])}" if len(params) > 2 else "")
    elif params:
        _line(ax, table, params[0], q, what, share)
    else:
        _bars(ax, table, q, what, share)
    ax.set_title(f"{Path(table.path).stem}: {what}, {len(table.rows)} runs (means over {over})", fontsize=11)
    return fig, notes


def plot_results(path: str, output: str, size: str | None = None, figure_name: str | None = None) -> list[str]:
    """Write the picture of the sweep results at ``path`` to ``output`` (atomically); its notes.

    Raises:
        UsageError: a bad size, format or figure, matplotlib missing.
        TableError: the results cannot be read.
        PlotError: nothing to draw, or the picture cannot be written.
    """
    fmt = output_format(output)
    wh = parse_size(size) if size is not None else SIZE
    _matplotlib()
    fig, notes = figure(read_table(path), wh, figure_name)
    save_figure(fig, output, fmt)
    return notes
