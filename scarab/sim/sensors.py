"""Sensor response models: distance to IR reading, light irradiance to ambient reading."""
from __future__ import annotations

import bisect
import math
import random
from typing import Callable

from .world import IRConfig, LightConfig


def ir_range(cfg: IRConfig) -> float:
    """How far (mm) an IR ray must look: beyond it the model reads 0."""
    if cfg.model == "linear":
        return cfg.range_mm
    if cfg.model == "exponential":
        return cfg.exp_a  # d = A * exp(B * r) reaches A at r = 0
    return cfg.table[-1][0]


def ir_response(cfg: IRConfig) -> Callable[[float], float]:
    """The noiseless reading (float, 0..max_reading) for an obstacle at ``d`` mm.

    linear: max_reading at 0 mm falling to 0 at ``range_mm`` (the report's simulator fit);
    exponential: the inverse of the report's real-robot fit d = A * exp(B * r);
    table: piecewise-linear through (distance, reading) points, flat before the first.
    """
    top = float(cfg.max_reading)
    if cfg.model == "linear":
        rng = cfg.range_mm
        return lambda d: top * (1.0 - d / rng) if d < rng else 0.0
    if cfg.model == "exponential":
        a, b = cfg.exp_a, cfg.exp_b

        def exponential(d: float) -> float:
            if d >= a:
                return 0.0
            if d <= 0:
                return top
            return min(top, math.log(d / a) / b)

        return exponential
    ds = [d for d, _ in cfg.table]
    rs = [float(r) for _, r in cfg.table]

    def table(d: float) -> float:
        if d <= ds[0]:
            return rs[0]
        if d >= ds[-1]:
            return 0.0
        i = bisect.bisect_right(ds, d)
        f = (d - ds[i - 1]) / (ds[i] - ds[i - 1])
        return rs[i - 1] + f * (rs[i] - rs[i - 1])

    return table


def noisy_reading(value: float, cfg: IRConfig, rng: random.Random) -> int:
    """Round a model reading after seeded Gaussian noise, clamped to 0..max_reading."""
    if cfg.noise and value:
        value *= 1.0 + rng.gauss(0.0, cfg.noise)
    if cfg.noise_floor:
        value += rng.gauss(0.0, cfg.noise_floor)
    r = int(round(value))
    return 0 if r < 0 else (cfg.max_reading if r > cfg.max_reading else r)


def light_reading(irradiance: float, cfg: LightConfig, rng: random.Random) -> int:
    """Ambient reading for an irradiance in lamp-intensity / m^2 (cosine-weighted).

    ``dark`` with no light, falling exponentially so that one unit lamp seen head-on at
    ``ref_distance_mm`` reads ``ref_reading``, and towards 0 in brighter light.
    """
    e_ref = 1.0 / (cfg.ref_distance_mm / 1000.0) ** 2
    k = math.log(cfg.dark / cfg.ref_reading) / e_ref
    value = cfg.dark * math.exp(-k * irradiance)
    if cfg.noise:
        value *= 1.0 + rng.gauss(0.0, cfg.noise)
    r = int(round(value))
    top = int(round(cfg.dark * 2))
    return 0 if r < 0 else (top if r > top else r)
