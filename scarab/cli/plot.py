"""``scarab plot LOG``: a picture of a recorded run (matplotlib, no display needed).

A sweep's results (``.csv``, ``.parquet``) are drawn by ``sweep_plot.py`` (the command
picks by the file's kind).

The map is drawn in the world's frame when the log has the simulator's world (walls,
lights, the true path of each robot, its contacts); the odometry path is the plan's
``position`` signal, got by replaying the log, placed at the robot's true start.  A log
from a robot has no world: the picture is then the odometry frame alone, and says so.
"""
from __future__ import annotations

import math
import os
import re
import tempfile
import textwrap
from dataclasses import dataclass, field

from ..errors import ScarabError, UsageError

#: what the picture uses, by role; the colours are the dashboard's where it has one
COLORS = {"wall": "#555555", "odometry": "#e07b00", "obstacles": "#2ca02c",
          "contact": "#d62728", "start": "#2ca02c", "end": "black", "light": "#f5c400", "target": "#e377c2"}
#: one per robot's true path, the first for a single robot
TRUE_COLORS = ("#1f5fbf", "#8e44ad", "#16a085", "#7f6000")
FORMATS = ("png", "svg", "pdf")
#: the body drawn at the end of an odometry-only path (a Khepera II; a world says its own)
ROBOT_RADIUS_MM = 35.0
#: the types of the signals drawn: odometry's (x, y, heading) and the mapped points (mm),
#: a list or the navigation library's Points (docs/library.md)
POSE, POINTS = "(Float, Float, Float)", ("List (Float, Float)", "Points")
TARGET = "Maybe (Float, Float)"
LEGEND_ORDER = ("walls", "light", "mapped", "true path", "odometry", "contact", "targets", "start", "end")


class PlotError(ScarabError):
    """A log that cannot be drawn (nothing in it to draw, a figure that cannot be written)."""


def _matplotlib():
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UsageError("scarab plot needs matplotlib, which is not installed",
                         "pip install 'scarab[plot]'") from None
    from matplotlib.figure import Figure

    return Figure


@dataclass
class Paths:
    """What a picture shows, in mm: per robot label, the true path; the odometry path; the map."""

    truth: dict[str, list[tuple[float, float, float, dict]]] = field(default_factory=dict)
    odometry: list[tuple[float, float, float]] = field(default_factory=list)
    odometry_robot: str | None = None
    obstacles: list[tuple[float, float]] = field(default_factory=list)
    #: each target the controller was given (its ``target`` signal's Just values), in turn
    targets: list[tuple[float, float]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def parse_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or not (100 <= int(m.group(1)) <= 10000 and 100 <= int(m.group(2)) <= 10000):
        raise UsageError(f"--size takes WIDTHxHEIGHT in pixels, 100 to 10000 each, not {text!r}")
    return int(m.group(1)), int(m.group(2))


def _start_pose(log, label: str | None) -> tuple[float, float, float] | None:
    """The world pose where the robot ``label`` started (the odometry frame's origin)."""
    world = log.world
    robots = log.header.get("truth", {}).get("robots", [])
    r = next((r for r in robots if r["label"] == label), None)
    if world is None or r is None:
        return None
    x, y, a = world["drawing"]["robots"][r["index"]]["start"]
    return x, y, a


def collect(log) -> Paths:
    """The paths of a log: truth as recorded, odometry and obstacles by replaying it."""
    from ..runtime.watch import find_signal
    from .runner import replay

    paths = Paths()
    for t, label, sample in log.truth:
        paths.truth.setdefault(label, []).append((sample["x"], sample["y"], sample["heading"], sample))
    types = {n["name"]: n["type"] for n in log.plan["nodes"]}
    position = find_signal(log.plan, "position")
    obstacles = find_signal(log.plan, "obstacles")
    target = find_signal(log.plan, "target")
    # the shapes docs/logs.md names; a signal of that name but another type is not drawn
    for name, want in ((position, (POSE,)), (obstacles, POINTS), (target, (TARGET,))):
        if name is not None and types[name] not in want:
            paths.notes.append(f"'{name}' is a {types[name]}, not a {' or '.join(want)}, so it is not drawn")
    position = position if position is not None and types[position] == POSE else None
    obstacles = obstacles if obstacles is not None and types[obstacles] in POINTS else None
    target = target if target is not None and types[target] == TARGET else None
    seen: dict[str, object] = {}

    def report(t, name, value):
        if name == position:
            paths.odometry.append(tuple(value))
        elif name == target:
            if value is not None and (not paths.targets or paths.targets[-1] != tuple(value.value)):
                paths.targets.append(tuple(value.value))
        else:
            seen[name] = value

    watch = [n for n in (position, obstacles, target) if n is not None]
    if watch:
        replay(log, watch=watch, report=report)
    robots = log.header.get("truth", {}).get("robots", [])
    driven = [r["label"] for r in robots if r.get("spec_robot") is not None]
    paths.odometry_robot = driven[0] if driven else None
    origin = _start_pose(log, paths.odometry_robot)
    if obstacles is not None:
        paths.obstacles = [tuple(p) for p in seen.get(obstacles, [])]
    if origin is not None:
        paths.odometry = [_to_world(origin, p) for p in paths.odometry]
        paths.obstacles = [_to_world(origin, (*p, 0.0))[:2] for p in paths.obstacles]
        paths.targets = [_to_world(origin, (*p, 0.0))[:2] for p in paths.targets]
    if not log.truth:
        paths.notes.append("no ground truth: the log was not recorded in the simulator, "
                           "so there are no walls and no true path (odometry frame)")
    poses = [n for n, ty in types.items() if ty == POSE]
    if find_signal(log.plan, "position") is None and poses:  # (a plan without odometry: nothing to say)
        paths.notes.append(f"the plan's pose is '{poses[0]}', not 'position', so there is no odometry path")
    if not paths.truth and not paths.odometry:
        raise PlotError(f"{log.path}: nothing to draw: the log has no ground truth "
                        "(record a run with --sim) and the plan has no 'position' signal")
    return paths


def _to_world(origin, p) -> tuple[float, float, float]:
    x0, y0, a0 = origin
    x, y, a = p
    c, s = math.cos(a0), math.sin(a0)
    return x0 + c * x - s * y, y0 + s * x + c * y, a0 + a


def _title(log) -> str:
    plan, world = log.plan, log.world
    end = log.end if log.end is not None else max((t for t, _, _ in log.events + log.truth), default=0.0)
    where = f"in world '{world['name']}' (seed {world['seed']})" if world else "without a simulator"
    return f"{plan.get('spec', '?')} {where}, {end:.1f} s"


def _draw_world(ax, drawing: dict) -> None:
    from matplotlib.collections import PolyCollection

    polys = [poly for poly in drawing["polygons"]]
    for x1, y1, x2, y2, th in drawing["segments"]:
        # a wall as the rectangle it is, so its thickness is to scale
        length = math.hypot(x2 - x1, y2 - y1) or 1.0
        nx, ny = -(y2 - y1) / length * th / 2, (x2 - x1) / length * th / 2
        polys.append([(x1 + nx, y1 + ny), (x2 + nx, y2 + ny), (x2 - nx, y2 - ny), (x1 - nx, y1 - ny)])
    ax.add_collection(PolyCollection(polys, facecolors=COLORS["wall"], edgecolors=COLORS["wall"],
                                     linewidths=0.5, label="walls", zorder=1))
    for i, (x, y, _) in enumerate(drawing["lights"]):
        ax.plot([x], [y], marker="*", markersize=14, color=COLORS["light"], markeredgecolor="#8a6d00",
                linestyle="none", label="light" if i == 0 else "_nolegend_", zorder=4)


def _robot(ax, x: float, y: float, a: float, radius: float, label: str) -> None:
    """The robot as the dashboard draws it: a black circle (to scale) with a red heading dot."""
    from matplotlib.patches import Circle

    ax.add_patch(Circle((x, y), radius, fill=False, edgecolor=COLORS["end"], linewidth=1.2, zorder=6))
    if label != "_nolegend_":  # the legend shows a circle, not a patch's square
        ax.plot([], [], linestyle="none", marker="o", markersize=10, markerfacecolor="none",
                markeredgecolor=COLORS["end"], label=label)
    ax.plot([x + 0.7 * radius * math.cos(a)], [y + 0.7 * radius * math.sin(a)], marker="o", markersize=3,
            color="red", zorder=7)


def draw(fig, log, paths: Paths, graph_png: str | None = None):
    """Draw ``paths`` of ``log`` into ``fig``; the map's axes."""
    # the legend has an axes of its own, so the layout makes room for it whatever the map's shape
    if graph_png is not None:
        import matplotlib.image

        image = matplotlib.image.imread(graph_png)
        # the graph runs left to right: a band under the map, as tall as its shape asks
        h, w = image.shape[:2]
        band = min(0.45, max(0.15, h / w * fig.get_figwidth() / fig.get_figheight()))
        grid = fig.add_gridspec(2, 2, height_ratios=[1 - band, band], width_ratios=[4, 1])
        gx = fig.add_subplot(grid[1, :])
        gx.imshow(image)
        gx.set_axis_off()
        gx.set_title("the controller's graph (scarab graph)", fontsize=9)
    else:
        grid = fig.add_gridspec(1, 2, width_ratios=[4, 1])
    ax, lax = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    lax.set_axis_off()
    world = log.world
    drawing = world["drawing"] if world else None
    if drawing:
        _draw_world(ax, drawing)
    radius = {r["label"]: drawing["robots"][r["index"]]["radius_mm"]
              for r in log.header.get("truth", {}).get("robots", [])} if drawing else {}
    if paths.obstacles:
        xs, ys = zip(*paths.obstacles)
        ax.plot(xs, ys, linestyle="none", marker=".", markersize=3, color=COLORS["obstacles"],
                label="mapped obstacles", zorder=2)
    _draw_truth(ax, paths, radius)
    if paths.targets:
        xs, ys = zip(*paths.targets)
        ax.plot(xs, ys, linestyle="none", marker="X", markersize=11, color=COLORS["target"],
                markeredgecolor="black", label="targets", zorder=8)
    if paths.odometry:
        xs, ys = [p[0] for p in paths.odometry], [p[1] for p in paths.odometry]
        ax.plot(xs, ys, color=COLORS["odometry"], linewidth=1.4, linestyle="--", label="odometry (position)",
                zorder=4)
        if not paths.truth:
            _robot(ax, *paths.odometry[-1], ROBOT_RADIUS_MM, "end")
    first = [pts[0] for pts in paths.truth.values()] or [paths.odometry[0]]
    ax.plot([p[0] for p in first], [p[1] for p in first], linestyle="none", marker="o", markersize=8,
            color=COLORS["start"], markeredgecolor="black", label="start", zorder=9)
    _limits(ax, drawing, paths)
    ax.set_aspect("equal", adjustable="box")
    ax.set_anchor("N")  # level with the legend's top; what the map's shape leaves free goes below
    ax.set_xlabel("x (mm)" if drawing else "x (mm, odometry frame)")
    ax.set_ylabel("y (mm)" if drawing else "y (mm, odometry frame)")
    ax.grid(True, color="#dddddd", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    ax.set_title(_title(log), fontsize=11)
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: next(
        (k for k, word in enumerate(LEGEND_ORDER) if labels[i].startswith(word)), len(LEGEND_ORDER)))
    lax.legend([handles[i] for i in order], [labels[i] for i in order], loc="upper left", fontsize=8,
               frameon=False, title=_stats(log, paths), title_fontsize=8, alignment="left")
    if paths.notes:
        text = "\n\n".join(textwrap.fill("note: " + n, 34) for n in paths.notes)
        lax.text(0.0, 0.0, text, transform=lax.transAxes, va="bottom", fontsize=8, color="#555555",
                 style="italic")
    return ax


def _draw_truth(ax, paths: Paths, radius: dict) -> None:
    """Each robot's true path, a cross where each collision began, the robot at the end."""
    many = len(paths.truth) > 1
    for k, (label, pts) in enumerate(paths.truth.items()):
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        # wide and light, so that an odometry path on top of it leaves it visible
        ax.plot(xs, ys, color=TRUE_COLORS[k % len(TRUE_COLORS)], linewidth=3.0, alpha=0.55,
                solid_capstyle="round", label=f"true path{': ' + label if many else ''}", zorder=3)
        hits = [(p[0], p[1]) for prev, p in zip(pts, pts[1:]) if p[3]["contacts"] > prev[3]["contacts"]]
        if hits:
            hx, hy = zip(*hits)
            ax.plot(hx, hy, linestyle="none", marker="X", markersize=9, color=COLORS["contact"],
                    markeredgecolor="white", zorder=8,
                    label=f"contact{'s' if len(hits) > 1 else ''}{': ' + label if many else ''} ({len(hits)})")
        _robot(ax, *pts[-1][:3], radius.get(label, ROBOT_RADIUS_MM), "end" if k == 0 else "_nolegend_")


def _limits(ax, drawing: dict | None, paths: Paths) -> None:
    """Axes that hold the arena and everything drawn (odometry may wander outside the arena)."""
    xs = [p[0] for pts in paths.truth.values() for p in pts] + [p[0] for p in paths.odometry + paths.obstacles]
    ys = [p[1] for pts in paths.truth.values() for p in pts] + [p[1] for p in paths.odometry + paths.obstacles]
    if drawing:
        w, h = drawing["arena"]
        xs += [0.0, w]
        ys += [0.0, h]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    pad = max(0.03 * max(x1 - x0, y1 - y0), 2 * ROBOT_RADIUS_MM)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)


def _stats(log, paths: Paths) -> str | None:
    """A few figures under the legend: distance, collisions, how far odometry drifted."""
    lines = []
    for label, pts in paths.truth.items():
        s = pts[-1][3]
        n = s["contacts"]
        lines.append(f"{label}: {s['distance_mm'] / 1000:.2f} m, {n} collision{'' if n == 1 else 's'}")
    robot = paths.truth.get(paths.odometry_robot or "")
    if robot and paths.odometry:
        (x, y, _), (ox, oy, _) = robot[-1][:3], paths.odometry[-1]
        lines.append(f"odometry error at the end: {math.hypot(x - ox, y - oy):.0f} mm")
    return "\n".join(lines) or None


def _graph_png(plan: dict, tmpdir: str) -> str:
    """The plan's graph as ``scarab graph -f png`` draws it (Graphviz), in ``tmpdir``."""
    from . import render

    try:
        data = render.image(render.dot(plan), "png", ("-Gdpi=110",))
    except render.RenderError as exc:
        if exc.missing:
            raise UsageError("--graph needs Graphviz's 'dot' program, which is not installed",
                             "install Graphviz (apt-get install graphviz), or leave out --graph") from None
        raise PlotError(str(exc)) from None
    out = os.path.join(tmpdir, "graph.png")
    with open(out, "wb") as fh:
        fh.write(data)
    return out


#: the width of a picture when no size is asked; its height then fits the map's shape
WIDTH_PX = 1000


def _fit_height(fig, ax, graph: bool) -> None:
    """Make the figure as tall as the map's shape asks, so no blank band is left under it."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ratio = abs(y1 - y0) / max(abs(x1 - x0), 1e-9)
    # the map's axes take about 72 % of the width; its title and labels about 1.1 inches
    height = min(max(0.72 * fig.get_figwidth() * ratio + 1.1, 4.0), 14.0)
    if graph:
        height /= 0.7  # the graph's band under the map
    fig.set_size_inches(fig.get_figwidth(), height)


def figure(log, size: tuple[int, int] | None = None, graph: bool = False):
    """The picture of ``log`` as a matplotlib Figure (nothing written), and its notes.

    ``size`` is (width, height) in pixels; by default the width is ``WIDTH_PX`` and the
    height fits the map.
    """
    Figure = _matplotlib()
    paths = collect(log)
    w, h = size or (WIDTH_PX, WIDTH_PX * 3 // 4)
    fig = Figure(figsize=(w / 100, h / 100), dpi=100, layout="constrained")
    with tempfile.TemporaryDirectory() as tmp:
        ax = draw(fig, log, paths, _graph_png(log.plan, tmp) if graph else None)
    if size is None:
        _fit_height(fig, ax, graph)
    return fig, paths.notes


def plot_log(path: str, output: str, size: str | None = None, graph: bool = False) -> list[str]:
    """Write the picture of the log at ``path`` to ``output`` (atomically); its notes.

    Raises:
        UsageError: a bad size or format, matplotlib missing.
        EventsError: the log cannot be read.
        PlotError: nothing to draw, or the picture cannot be written.
    """
    from ..runtime.record import load_log

    fmt = output_format(output)
    wh = parse_size(size) if size is not None else None
    _matplotlib()
    fig, notes = figure(load_log(path), wh, graph)
    save_figure(fig, output, fmt)
    return notes


def output_format(output: str) -> str:
    """The picture's format from its file's name (png, svg, pdf).

    Raises:
        UsageError: another extension.
    """
    fmt = os.path.splitext(output)[1].lstrip(".").lower()
    if fmt not in FORMATS:
        raise UsageError(f"cannot write a picture as '{output}': name it .png, .svg or .pdf")
    return fmt


def save_figure(fig, output: str, fmt: str) -> None:
    """Write a figure atomically (a temporary file beside it, then renamed).

    Raises:
        PlotError: it cannot be written.
    """
    tmp = output + ".part"
    try:
        fig.savefig(tmp, format=fmt, dpi=100)
    except OSError as exc:
        raise PlotError(f"cannot write {output}: {exc.strerror or exc}") from None
    os.replace(tmp, output)

