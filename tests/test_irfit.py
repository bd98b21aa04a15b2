"""The IR calibration fit (``scarab.robots.irfit``): known curves come back, bad pairs are told."""
from __future__ import annotations

import math
import random

import pytest

from scarab.robots.irfit import FitError, calibrate, fit_exponential, fit_linear


def _pairs(f, readings, sigma=0.0, seed=1):
    rng = random.Random(seed)
    return [(f(r) + rng.gauss(0.0, sigma), float(r)) for r in readings]


def test_a_line_without_noise_is_recovered_exactly():
    got = fit_linear(_pairs(lambda r: 50 - 0.05 * r, range(0, 1000, 37)))
    assert got.kind == "lin" and got.pairs == 28
    assert got.a == pytest.approx(50, abs=1e-9) and got.b == pytest.approx(-0.05, abs=1e-12)
    assert got.rms < 1e-9 and got.max_error < 1e-9


def test_an_exponential_without_noise_is_recovered_exactly():
    got = fit_exponential(_pairs(lambda r: 87.62 * math.exp(-0.0066 * r), range(10, 1000, 30)))
    assert got.kind == "exp"
    assert got.a == pytest.approx(87.62, rel=1e-9) and got.b == pytest.approx(-0.0066, rel=1e-9)
    assert got.rms < 1e-8


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_noisy_pairs_give_the_curve_within_their_noise(seed):
    exp = fit_exponential(_pairs(lambda r: 87.62 * math.exp(-0.0066 * r), range(10, 700, 20), 0.5, seed))
    assert exp.a == pytest.approx(87.62, rel=0.02) and exp.b == pytest.approx(-0.0066, rel=0.03)
    assert 0.3 < exp.rms < 0.7  # about the noise's 0.5 mm
    lin = fit_linear(_pairs(lambda r: 40 - 0.04 * r, range(0, 1000, 25), 0.5, seed))
    assert lin.a == pytest.approx(40, abs=0.5) and lin.b == pytest.approx(-0.04, rel=0.02)


def test_the_exponential_fit_minimises_the_distance_error_not_the_log_error():
    # noise in mm weighs far pairs (large d) as much as near ones; a fit of ln d would not
    pairs = _pairs(lambda r: 87.62 * math.exp(-0.0066 * r), range(10, 900, 15), 1.0, 7)
    got = fit_exponential(pairs)

    def sse(a, b):
        return sum((d - a * math.exp(b * r)) ** 2 for d, r in pairs)

    best = sse(got.a, got.b)
    for da, db in ((1e-3, 0), (-1e-3, 0), (0, 1e-6), (0, -1e-6), (1e-3, 1e-6), (-1e-3, -1e-6)):
        assert sse(got.a * (1 + da), got.b * (1 + db * 1e3)) > best
    assert got.rms == pytest.approx(math.sqrt(best / len(pairs)))


def test_the_errors_are_rms_and_the_largest_in_mm():
    got = fit_linear([(0.0, 0.0), (1.0, 1.0), (3.0, 2.0)])  # the line d = -1/6 + 3/2 r
    res = [0 - (-1 / 6), 1 - (-1 / 6 + 1.5), 3 - (-1 / 6 + 3)]
    assert got.rms == pytest.approx(math.sqrt(sum(e * e for e in res) / 3))
    assert got.max_error == pytest.approx(1 / 3)
    assert got.errors([(10.0, 0.0)]) == pytest.approx((10 + 1 / 6, 10 + 1 / 6))


@pytest.mark.parametrize("pairs, message", [
    ([(5.0, 300.0)], "1 pair: a fit needs at least 2"),
    ([], "0 pairs: a fit needs at least 2"),
    ([(5.0, 300.0), (6.0, 300.0)], "every pair has the reading 300: a fit needs two readings or more"),
    ([(5.0, 300.0), (float("nan"), 200.0)], "a pair is not a finite number"),
])
def test_pairs_no_curve_fits_are_told(pairs, message):
    for f in (fit_linear, fit_exponential):
        with pytest.raises(FitError) as exc:
            f(pairs)
        assert str(exc.value) == message


def test_an_exponential_needs_distances_above_0():
    with pytest.raises(FitError) as exc:
        fit_exponential([(0.0, 900.0), (-1.0, 1000.0), (5.0, 500.0)])
    assert str(exc.value) == "an exponential fit needs two readings at distances above 0 mm"


def _samples(curves, distances, top=1023):
    """Calibrator samples: readings of eight sensors, ``curves[i]`` giving sensor i's (or 0)."""
    out = []
    for d in distances:
        out.append((d, [min(top, max(0, round(curves[i](d)))) if i in curves else 0 for i in range(8)]))
    return out


def _linear(a, b):
    return lambda d: (d - a) / b  # the reading where d = a + b r


def test_saturated_and_blind_readings_are_left_out():
    samples = _samples({2: _linear(50, -0.05)}, [0.5 * k for k in range(0, 120)])
    cal = calibrate(samples, [2])
    (s,) = cal.sensors
    assert all(0 < r < 1023 for _, r in s.pairs)
    assert len(s.pairs) == len([d for d, _ in samples if 50 - 0.05 * 1023 < d < 50])
    assert s.best.kind == "lin" and s.best.a == pytest.approx(50, abs=0.05)


def test_alike_sensors_share_one_fit_and_the_options_say_so():
    curves = {2: _linear(50, -0.05), 3: _linear(50.2, -0.05)}
    cal = calibrate(_samples(curves, [5 + 2.4 * k for k in range(20)]), [2, 3])
    assert cal.common and [s.problem for s in cal.sensors] == [None, None]
    opts = cal.options()
    assert opts[::2] == ["--ir-lin-a", "--ir-lin-b"]  # rounded readings: about a = 50.1, b = -0.05
    assert float(opts[1]) == pytest.approx(50.1, abs=0.01) and float(opts[3]) == pytest.approx(-0.05, rel=1e-3)


def test_sensors_that_differ_get_their_own_options_over_the_common_one():
    curves = {2: _linear(50, -0.05), 3: _linear(40, -0.04)}
    cal = calibrate(_samples(curves, [5 + 2.4 * k for k in range(16)]), [2, 3])
    assert not cal.common
    opts = cal.options()
    assert opts[:2] == ["--ir-lin-a", opts[1]] and opts[4:] == [
        "--ir-2-lin-a", "50", "--ir-2-lin-b", "-0.05", "--ir-3-lin-a", "40", "--ir-3-lin-b", "-0.04"]
    # with a tolerance as large as their difference, one fit does again
    assert calibrate(_samples(curves, [5 + 2.4 * k for k in range(16)]), [2, 3], tolerance=10).common


def test_a_sensor_that_saw_nothing_is_named_and_the_others_are_fitted():
    cal = calibrate(_samples({2: _linear(50, -0.05)}, [5 + 2.4 * k for k in range(16)]), [2, 6])
    assert [s.problem for s in cal.sensors] == [None, "saw nothing: all 16 readings were 0"]
    assert cal.options() == ["--ir-lin-a", "50", "--ir-lin-b", "-0.05"]


def test_no_sensor_to_fit_is_an_error_naming_each():
    samples = _samples({3: lambda d: 5000}, [5.0, 7.0, 9.0])
    with pytest.raises(FitError) as exc:
        calibrate(samples, [2, 3])
    assert str(exc.value) == ("no sensor could be fitted (sensor 2 saw nothing: all 3 readings were 0; "
                              "sensor 3 every reading was 0 or 1023 (too near the wall))")
    with pytest.raises(FitError) as exc:
        calibrate([], [2])
    assert str(exc.value) == "no pairs were recorded"


def test_max_dist_leaves_the_farther_samples_out():
    samples = _samples({2: _linear(50, -0.05)}, [5 + 2.4 * k for k in range(16)])
    cal = calibrate(samples, [2], max_dist=20)
    assert max(d for d, _ in cal.sensors[0].pairs) <= 20 and len(cal.sensors[0].pairs) == 7
    with pytest.raises(FitError) as exc:
        calibrate(samples, [2], max_dist=4)
    assert str(exc.value) == "no pair was recorded within 4 mm"
