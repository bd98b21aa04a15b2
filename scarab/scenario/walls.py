"""How much of a world's walls a controller mapped, and where its map has holes.

The definitions, also in docs/scenarios.md.  Every wall's centre line (the arena's boundary
walls when it has them, each segment, each piece of a polyline, each side of a polygon or
a box) is cut into equal pieces no longer than ``spacing`` mm.  A piece is *mapped* when
some obstacle point, placed in the world, lies within ``within`` mm of the wall's surface
at the piece's middle: within ``within + thickness / 2`` of that middle (a polygon's or a
box's sides have no thickness; their outline is the surface).

- ``walls_mapped``: the mapped length over the total length, 0..1.
- ``wall_gaps``: the holes in the map along walls the robot did map.  A wall's outline is
  a chain of pieces (the arena's boundary, a box and a polygon are closed chains; a
  segment and a polyline open ones).  A gap is a run of unmapped pieces at least
  ``min_length`` mm long with mapped pieces at both ends, on one chain: where a wall
  follower drifted away from the wall it followed and came back (report 4.2.1, figure
  4.2).  A wall never mapped at all has no gap: it was not followed.
"""
from __future__ import annotations

import math
from typing import Iterable

Point = tuple[float, float]


def wall_chains(world) -> list[tuple[list[tuple[Point, Point, float]], bool]]:
    """Each wall's outline: its lines ``(a, b, half thickness)`` in order, and whether it is closed."""
    chains: list[tuple[list[tuple[Point, Point, float]], bool]] = []
    if world.arena.walls:
        w, h, t = world.arena.width, world.arena.height, world.arena.thickness
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        chains.append(([(a, b, t / 2) for a, b in zip(corners, corners[1:] + corners[:1])], True))
    for wall in world.walls:
        solid = wall.box is not None or wall.polygon is not None
        chains.append(([(a, b, 0.0 if solid else wall.thickness / 2) for a, b in wall.segments()], solid))
    return chains


def _cut(lines, spacing: float) -> list[tuple[float, float, float, float]]:
    pieces = []
    for (ax, ay), (bx, by), half in lines:
        length = math.hypot(bx - ax, by - ay)
        if length == 0.0:
            continue
        n = max(1, math.ceil(length / spacing - 1e-9))
        for i in range(n):
            f = (i + 0.5) / n
            pieces.append((ax + f * (bx - ax), ay + f * (by - ay), half, length / n))
    return pieces


def wall_pieces(world, spacing: float) -> list[tuple[float, float, float, float]]:
    """``(x, y, half thickness, length)`` of every piece of every wall of ``world``."""
    return [p for lines, _ in wall_chains(world) for p in _cut(lines, spacing)]


def _mapped(pieces, points: list[Point], within: float) -> list[bool]:
    """For each piece, whether a point lies within ``within`` of the wall's surface at its middle."""
    if not pieces:
        return []
    reach = within + max(p[2] for p in pieces)
    cell = max(reach, 1.0)
    grid: dict[tuple[int, int], list[Point]] = {}
    for x, y in points:
        grid.setdefault((math.floor(x / cell), math.floor(y / cell)), []).append((x, y))
    out = []
    for x, y, half, _ in pieces:
        r2 = (within + half) ** 2
        i, j = math.floor(x / cell), math.floor(y / cell)
        out.append(any((px - x) ** 2 + (py - y) ** 2 <= r2
                       for di in (-1, 0, 1) for dj in (-1, 0, 1) for px, py in grid.get((i + di, j + dj), ())))
    return out


def to_world(points: Iterable[Point], start: tuple[float, float, float]) -> list[Point]:
    """Map-frame points (the odometry frame: origin at the robot's start, x along its heading) in the world."""
    x0, y0, a = start
    c, s = math.cos(a), math.sin(a)
    return [(x0 + c * x - s * y, y0 + s * x + c * y) for x, y in points]


def mapped_share(world, points: Iterable[Point], within: float, spacing: float) -> tuple[float, int, int]:
    """The share of wall length mapped by ``points`` (world frame), and the pieces mapped and in all."""
    pieces = wall_pieces(world, spacing)
    if not pieces:
        return 0.0, 0, 0
    flags = _mapped(pieces, list(points), within)
    total = sum(p[3] for p in pieces)
    mapped_length = sum(p[3] for p, f in zip(pieces, flags) if f)
    return mapped_length / total, sum(flags), len(pieces)


def wall_gaps(world, points: Iterable[Point], within: float, spacing: float, min_length: float) -> list[float]:
    """The lengths (mm) of the gaps in the mapped walls (see the module docstring), chain by chain."""
    points = list(points)
    gaps: list[float] = []
    for lines, closed in wall_chains(world):
        pieces = _cut(lines, spacing)
        flags = _mapped(pieces, points, within)
        if not any(flags):
            continue
        runs = list(zip(flags, (p[3] for p in pieces)))
        if closed:  # start at a mapped piece, so every unmapped run has mapped ends
            first = flags.index(True)
            runs = runs[first:] + runs[:first]
        else:  # only between the first and the last mapped pieces
            last = len(flags) - 1 - flags[::-1].index(True)
            runs = runs[flags.index(True):last + 1]
        gap = 0.0
        for mapped, length in runs:
            if mapped:
                if gap >= min_length:
                    gaps.append(gap)
                gap = 0.0
            else:
                gap += length
        if gap >= min_length:  # a closed chain's last run ends at its first, mapped, piece
            gaps.append(gap)
    return gaps


__all__ = ["mapped_share", "to_world", "wall_chains", "wall_gaps", "wall_pieces"]
