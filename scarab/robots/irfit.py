"""Fitting an IR sensor's reading -> distance curve to (distance, reading) pairs (report 3.5, 4.4).

Two models, the ones the robot's ``ir_calibration`` takes: linear, d = a + b r, and
exponential, d = a e^(b r).  Both are least squares on the distance (the residual is
d - f(r), in mm).  The linear fit is closed form.  The exponential one starts from the
least-squares line through (r, ln d), which weights near and far pairs unequally, then
minimises the squared distance error itself by Gauss-Newton with step halving.  Plain
Python: the calibrator needs no numerical library, and a robot run can import it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

from ..errors import ScarabError

#: the kinds, as ``--ir-KIND-a`` options spell them
LIN, EXP = "lin", "exp"


class FitError(ScarabError, ValueError):
    """Pairs a curve cannot be fitted to (too few, or all at one reading)."""


@dataclass(frozen=True)
class Fit:
    """One fitted curve and how far it is from the pairs it was fitted to (mm)."""

    kind: str
    a: float
    b: float
    rms: float
    max_error: float
    pairs: int

    def distance(self, reading: float) -> float:
        """The distance (mm) the curve gives for a reading."""
        if self.kind == LIN:
            return self.a + self.b * reading
        return self.a * math.exp(self.b * reading)

    def errors(self, pairs: Sequence[tuple[float, float]]) -> tuple[float, float]:
        """The curve's RMS and largest error (mm) over other ``(distance, reading)`` pairs."""
        return _errors(self.distance, pairs)


def _errors(f: Callable[[float], float], pairs: Sequence[tuple[float, float]]) -> tuple[float, float]:
    res = [d - f(r) for d, r in pairs]
    return math.sqrt(sum(e * e for e in res) / len(res)), max(abs(e) for e in res)


def _line(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float]:
    """Least squares y = a + b x (the caller makes sure the x are not all equal)."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return my - b * mx, b


def _check(pairs: Sequence[tuple[float, float]]) -> None:
    if len(pairs) < 2:
        raise FitError(f"{len(pairs)} pair{'s' if len(pairs) != 1 else ''}: a fit needs at least 2")
    if len({r for _, r in pairs}) < 2:
        raise FitError(f"every pair has the reading {pairs[0][1]:g}: a fit needs two readings or more")
    if not all(math.isfinite(d) and math.isfinite(r) for d, r in pairs):
        raise FitError("a pair is not a finite number")


def fit_linear(pairs: Sequence[tuple[float, float]]) -> Fit:
    """The least-squares line d = a + b r through ``(distance, reading)`` pairs.

    Raises:
        FitError: fewer than two pairs, or a single reading.
    """
    _check(pairs)
    a, b = _line([r for _, r in pairs], [d for d, _ in pairs])
    rms, worst = _errors(lambda r: a + b * r, pairs)
    return Fit(LIN, a, b, rms, worst, len(pairs))


def fit_exponential(pairs: Sequence[tuple[float, float]], iterations: int = 100) -> Fit:
    """The least-squares curve d = a e^(b r) through ``(distance, reading)`` pairs.

    Raises:
        FitError: fewer than two pairs, a single reading, or fewer than two pairs at a
            distance above 0 (the starting line is fitted to ln d).
    """
    _check(pairs)
    positive = [(d, r) for d, r in pairs if d > 0]
    if len({r for _, r in positive}) < 2:
        raise FitError("an exponential fit needs two readings at distances above 0 mm")
    # readings scaled to about 1, so that the two unknowns are of a size
    scale = max(abs(r) for _, r in pairs) or 1.0
    ss = [r / scale for _, r in pairs]
    ds = [d for d, _ in pairs]
    ln_a, c = _line([r / scale for _, r in positive], [math.log(d) for d, _ in positive])
    a = math.exp(ln_a)

    def sse(a: float, c: float) -> float:
        return sum((d - a * math.exp(c * s)) ** 2 for d, s in zip(ds, ss))

    best = sse(a, c)
    for _ in range(iterations):
        # normal equations of the linearised problem: J^T J step = J^T residual
        jaa = jac = jcc = ga = gc = 0.0
        for d, s in zip(ds, ss):
            e = math.exp(c * s)
            ja, jc, res = e, a * s * e, d - a * e
            jaa, jac, jcc = jaa + ja * ja, jac + ja * jc, jcc + jc * jc
            ga, gc = ga + ja * res, gc + jc * res
        det = jaa * jcc - jac * jac
        if det <= 0 or not math.isfinite(det):
            break
        da, dc = (jcc * ga - jac * gc) / det, (jaa * gc - jac * ga) / det
        step = 1.0
        while step > 1e-6:  # halve the step until the error falls
            trial = sse(a + step * da, c + step * dc)
            if trial < best:
                break
            step /= 2
        else:
            break  # no step lowers the error: converged
        a, c = a + step * da, c + step * dc
        improved, best = best - trial, trial
        if improved <= 1e-12 * max(best, 1e-300):
            break
    b = c / scale
    rms, worst = _errors(lambda r: a * math.exp(b * r), pairs)
    return Fit(EXP, a, b, rms, worst, len(pairs))


def fit(kind: str, pairs: Sequence[tuple[float, float]]) -> Fit:
    """``fit_linear`` or ``fit_exponential`` by kind (``lin``, ``exp``)."""
    return fit_linear(pairs) if kind == LIN else fit_exponential(pairs)




# -- calibrating sensors from a run's pairs -------------------------------------------
@dataclass(frozen=True)
class SensorFit:
    """One sensor's pairs and both fits, or why it could not be fitted (``problem``)."""

    sensor: int
    pairs: tuple[tuple[float, float], ...]
    lin: Fit | None = None
    exp: Fit | None = None
    problem: str | None = None

    @property
    def best(self) -> Fit:
        """The fit with the smaller RMS error (the linear one when they tie)."""
        return _best(self.lin, self.exp)


def _best(lin: Fit | None, exp: Fit | None) -> Fit:
    if exp is None or (lin is not None and lin.rms <= exp.rms):
        return lin
    return exp


@dataclass(frozen=True)
class Calibration:
    """What ``calibrate`` found: per sensor, together, and whether one fit does for all."""

    sensors: tuple[SensorFit, ...]
    #: both fits over the pairs of every fitted sensor, and the better of them
    together: SensorFit
    #: True when the better common fit is, for each fitted sensor, within the tolerance
    #: of that sensor's own best fit (RMS): then one pair of options does for all
    common: bool

    @property
    def fitted(self) -> list[SensorFit]:
        return [s for s in self.sensors if s.problem is None]

    def options(self, digits: int = 5) -> list[str]:
        """The ``scarab run`` options that set the fits: the common one, and each sensor's
        own (``--ir-N-...``) when they differ, each number written with ``digits``
        significant digits."""
        out = _fit_options("--ir-", self.together.best, digits)
        if not self.common:
            for s in self.fitted:
                out += _fit_options(f"--ir-{s.sensor}-", s.best, digits)
        return out


def number(x: float, digits: int = 5) -> str:
    """``x`` with ``digits`` significant digits, as options and reports write it."""
    return f"{x:.{digits}g}"


def _fit_options(prefix: str, f: Fit, digits: int) -> list[str]:
    return [f"{prefix}{f.kind}-a", number(f.a, digits), f"{prefix}{f.kind}-b", number(f.b, digits)]


def _sensor(sensor: int, samples: Sequence[tuple[float, Sequence[int]]], max_reading: int) -> SensorFit:
    readings = [r[sensor] for _, r in samples]
    pairs = tuple((d, float(r[sensor])) for d, r in samples if 0 < r[sensor] < max_reading)
    n = len(readings)
    if not any(readings):
        return SensorFit(sensor, pairs, problem=f"saw nothing: all {n} readings were 0")
    if not pairs:
        return SensorFit(sensor, pairs, problem=f"every reading was 0 or {max_reading} (too near the wall)")
    fits = {}
    for kind in (LIN, EXP):
        try:
            fits[kind] = fit(kind, pairs)
        except FitError as exc:
            if kind == LIN:
                return SensorFit(sensor, pairs, problem=str(exc))
    return SensorFit(sensor, pairs, fits[LIN], fits.get(EXP))


def calibrate(samples: Sequence[tuple[float, Sequence[int]]], sensors: Sequence[int],
              max_reading: int = 1023, tolerance: float = 1.0, max_dist: float | None = None) -> Calibration:
    """Fit both curves to each sensor's pairs, and to all of them together.

    ``samples`` are ``(distance mm, readings)`` as the calibrator records them.  A
    sensor's pairs are those whose reading says something: above 0 (it saw the wall)
    and below ``max_reading`` (not saturated).  ``tolerance`` (mm RMS) is how much
    worse than its own the common fit may be for a sensor, for one fit to do for all.
    ``max_dist`` leaves out the samples farther than it (mm): the range the fit will be
    trusted over (the robot's ``ir_max_dist``) is then fitted best.

    Raises:
        FitError: no sample, or no sensor could be fitted (each one's reason is given).
    """
    if not samples:
        raise FitError("no pairs were recorded")
    if max_dist is not None:
        samples = [(d, r) for d, r in samples if d <= max_dist]
        if not samples:
            raise FitError(f"no pair was recorded within {max_dist:g} mm")
    per = tuple(_sensor(s, samples, max_reading) for s in sensors)
    fitted = [s for s in per if s.problem is None]
    if not fitted:
        raise FitError("no sensor could be fitted (" + "; ".join(f"sensor {s.sensor} {s.problem}" for s in per) + ")")
    pooled = tuple(p for s in fitted for p in s.pairs)
    together = _sensor_of(pooled)
    common = all(together.best.errors(s.pairs)[0] <= s.best.rms + tolerance for s in fitted)
    return Calibration(per, together, common)


def _sensor_of(pairs: tuple[tuple[float, float], ...]) -> SensorFit:
    """Both fits over pooled pairs (sensor -1: all of them)."""
    lin = fit_linear(pairs)
    try:
        exp: Fit | None = fit_exponential(pairs)
    except FitError:
        exp = None
    return SensorFit(-1, pairs, lin, exp)


__all__ = ["EXP", "Calibration", "Fit", "FitError", "LIN", "SensorFit", "calibrate", "fit",
           "fit_exponential", "fit_linear", "number"]
