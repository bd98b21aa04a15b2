"""Ray and proximity queries on a pymunk space, without the per-call wrapper objects.

pymunk's ``Space.segment_query_first`` allocates a query struct, a Shape lookup, two
Vec2d and a result object per call; sensing casts thousands of rays per simulated
second, and that overhead is about half the cost of a ray.  When pymunk's cffi layer
is reachable (pymunk 6 and 7) we call Chipmunk directly with one reused struct; if a
future pymunk hides it, we fall back to the public API with identical results
(tests/test_sim_sensors.py checks that both agree).
"""
from __future__ import annotations

import pymunk

try:  # private but stable across pymunk 6.x and 7.x; see the module docstring
    from pymunk._chipmunk import ffi as _ffi, lib as _lib
except ImportError:  # pragma: no cover - depends on the installed pymunk
    _ffi = _lib = None


class Queries:
    """Fast first-hit ray and nearest-shape tests on one space."""

    def __init__(self, space: pymunk.Space, fast: bool = True) -> None:
        self.space = space
        self._sp = getattr(space, "_space", None) if fast and _lib is not None else None
        if self._sp is not None:
            self._seg = _ffi.new("cpSegmentQueryInfo *")
            self._pt = _ffi.new("cpPointQueryInfo *")
            self._null = _ffi.NULL
        self.fast = self._sp is not None

    def ray(self, start: tuple[float, float], end: tuple[float, float],
            filt: pymunk.ShapeFilter) -> float | None:
        """Fraction (0..1) of the way from start to end of the first hit, or None."""
        if self._sp is not None:
            if _lib.cpSpaceSegmentQueryFirst(self._sp, start, end, 0.0, filt, self._seg) == self._null:
                return None
            return self._seg.alpha
        hit = self.space.segment_query_first(start, end, 0.0, filt)
        return None if hit is None else hit.alpha

    def anything_within(self, point: tuple[float, float], distance: float,
                        filt: pymunk.ShapeFilter) -> bool:
        """True when some shape (passing the filter) lies within ``distance`` of ``point``."""
        if self._sp is not None:
            return _lib.cpSpacePointQueryNearest(self._sp, point, distance, filt, self._pt) != self._null
        return self.space.point_query_nearest(point, distance, filt) is not None
