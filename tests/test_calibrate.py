"""``scarab calibrate``: the calibrator's fit in the simulator matches the simulator's own
response model; the report, its options and its errors as a user sees them."""
from __future__ import annotations

import math
import os
import subprocess
import sys

import pytest

from scarab.cli.calibrate import Collected, collect, report
from scarab.robots.irfit import calibrate
from scarab.robots.khepera2 import KHEPERA2 as MODEL
from scarab.sim import load_world
from scarab.sim.sensors import ir_response
from scarab.sim.server import KheperaServer

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WORLD = os.path.join(ROOT, "worlds", "calibration.yaml")
SPEC = os.path.join(ROOT, "specs", "ir_calibration.yaml")


def scarab(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120)


def _world(tmp_path, ir: str | None) -> str:
    """The calibration world, its robot's IR model changed to ``ir`` (a YAML mapping)."""
    text = open(WORLD, encoding="utf-8").read()
    if ir:
        text = text.replace("heading: 0}", "heading: 0}\n    ir: " + ir)
    path = tmp_path / "world.yaml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("ir, kind", [(None, "lin"), ("{model: exponential}", "exp"),
                                      ("{model: linear, range_mm: 40, noise: 0.03}", "lin")])
def test_the_fit_lies_within_10_percent_of_the_simulators_model(tmp_path, ir, kind):
    world = _world(tmp_path, ir)
    got, code = collect(SPEC, {}, world, None, None, 60.0, [], cache=False)
    assert code == 0 and got.done
    cal = calibrate(got.samples, [2, 3])
    assert cal.common and [s.problem for s in cal.sensors] == [None, None]
    best = cal.together.best
    assert best.kind == kind
    # the model's distance for a reading: invert the simulator's noiseless response
    response = ir_response(load_world(world).robots[0].ir)
    readings = [r for _, r in cal.together.pairs]
    for r in range(int(min(readings)), int(max(readings)) + 1):
        lo, hi = 0.0, 200.0
        for _ in range(60):  # the response falls with distance: bisect for response(d) = r
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if response(mid) > r else (lo, mid)
        model = (lo + hi) / 2
        assert abs(best.distance(r) - model) <= 0.1 * model, (r, best.distance(r), model)


def test_the_report_is_printed_whole_with_the_options():
    r = scarab("calibrate", "--sim", "worlds/calibration.yaml")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    assert r.stdout == """\
41 pairs in 12.5 s, distances 7.4 to 103.4 mm
sensor 2: 18 pairs, readings 880 to 41 at 7.4 to 48.0 mm
  linear       d = 50.011 - 0.048745 r       RMS 0.21 mm, max 0.45 mm  (better)
  exponential  d = 55.187 e^(-0.0016894 r)   RMS 2.35 mm, max 5.08 mm
sensor 3: 18 pairs, readings 861 to 41 at 7.4 to 48.0 mm
  linear       d = 50.131 - 0.049245 r       RMS 0.19 mm, max 0.54 mm  (better)
  exponential  d = 55.291 e^(-0.0017004 r)   RMS 2.39 mm, max 5.39 mm
sensors 2, 3 together: 36 pairs
  linear       d = 50.07 - 0.048992 r        RMS 0.22 mm, max 0.49 mm  (better)
  exponential  d = 55.238 e^(-0.0016949 r)   RMS 2.37 mm, max 5.44 mm
one fit does for them all
options: --ir-lin-a 50.07 --ir-lin-b -0.048992
"""


def test_sensors_that_differ_get_options_each():
    got = Collected(t_end=3.0)
    for k in range(10):
        d = 5 + 2.4 * k
        got.samples.append((d, [0, 0, round((50 - d) / 0.05), round((40 - d) / 0.04), 0, 0, 0, 0]))
    lines = report(got, [2, 3], 1.0, 1023)
    assert lines[0] == "10 pairs in 3.0 s, distances 5.0 to 26.6 mm"
    assert lines[1] == "sensor 2: 10 pairs, readings 900 to 468 at 5.0 to 26.6 mm"
    assert lines[-2] == ("the sensors differ (the common fit is more than 1 mm RMS worse for one): "
                         "each gets its own")
    assert lines[-1].startswith("options: --ir-lin-a ") and lines[-1].endswith(
        " --ir-2-lin-a 50 --ir-2-lin-b -0.05 --ir-3-lin-a 40 --ir-3-lin-b -0.04")


def test_a_sensor_that_saw_nothing_is_named_in_the_report():
    r = scarab("calibrate", "--sim", "worlds/calibration.yaml", "--sensors", "2,6")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[4] == "sensor 6: saw nothing: all 41 readings were 0; not fitted"
    assert lines[5] == "options: --ir-lin-a 50.011 --ir-lin-b -0.048745" and len(lines) == 6


@pytest.mark.parametrize("args, code, message", [
    ([], 2, "error: scarab calibrate needs a robot or a world\n"
            "  hint: give --sim worlds/calibration.yaml, or a robot (--serial PORT / --tcpip HOST:PORT)\n"),
    (["--sim", "worlds/empty.yaml"], 1,
     "error: no sensor could be fitted (sensor 2 saw nothing: all 41 readings were 0; "
     "sensor 3 saw nothing: all 41 readings were 0)\n"
     "  hint: face the wall with the sensors to fit (--sensors), nearer than they can see\n"),
    (["--sim", "worlds/calibration.yaml", "--duration", "0.2"], 1,
     "error: the run recorded no pairs (it ended at 0.2 s)\n"
     "  hint: the calibrator records a pair every 300 ms: give it time (--duration) "
     "and check that the robot answers\n"),
    (["--sim", "worlds/calibration.yaml", "--max-dist", "4"], 1,
     "error: no pair was recorded within 4 mm (--max-dist)\n"
     "  hint: the nearest was at 7.4 mm: give a --max-dist beyond it\n"),
    (["--sim", "worlds/calibration.yaml", "--sensors", "2,8"], 2,
     "error: --sensors: '8' is not a sensor number (0 to 7)\n  hint: give sensor numbers with commas: --sensors 2,3\n"),
    (["--sim", "worlds/calibration.yaml", "--spec", "specs/fsm_square.yaml"], 2,
     "error: specs/fsm_square.yaml is not a calibrator: it needs the outputs pair and done, and one unnamed robot\n"
     "  hint: see specs/ir_calibration.yaml\n"),
    (["--sim", "worlds/calibration.yaml", "--spec", "nope.yaml"], 2,
     "error: no such spec: nope.yaml\n"
     "  hint: run from Scarab's directory (it has specs/ir_calibration.yaml), or give --spec PATH\n"),
    (["--sim", "worlds/calibration.yaml", "--axle", "0"], 2,
     "error: option --axle: must be > 0, got 0\n  hint: scarab run --help lists the robot options "
     "(scarab run SPEC --serial PORT, --tcpip HOST:PORT, ...)\n"),
])
def test_bad_input_is_a_message_not_a_traceback(args, code, message):
    r = scarab("calibrate", *args)
    assert (r.returncode, r.stderr, r.stdout) == (code, message, "")


def test_a_run_cut_short_warns_and_fits_what_it_has():
    r = scarab("calibrate", "--sim", "worlds/calibration.yaml", "--duration", "3")
    assert r.returncode == 0
    assert r.stderr == ("warning: the calibrator had not finished when the run ended at 3.0 s (--duration); "
                        "fitting the pairs it recorded\n")
    assert r.stdout.startswith("10 pairs in 3.0 s, distances 7.4 to 28.8 mm\n")


def test_on_a_robot_over_tcp_it_backs_away_fits_and_stops():
    world = load_world(WORLD)
    with KheperaServer(world, port=0, speed=3.0, push_ms=25) as server:
        r = scarab("calibrate", "--tcpip", f"127.0.0.1:{server.ports[0]}")
        truth = server.truth()[0]
    assert r.returncode == 0, r.stderr
    assert r.stderr.startswith("Put the robot facing a wall squarely, its front sensors 5 mm from it.")
    options = r.stdout.splitlines()[-1].split()
    assert options[:2] == ["options:", "--ir-lin-a"] and options[3] == "--ir-lin-b"
    a, b = float(options[2]), float(options[4])
    assert a == pytest.approx(50, rel=0.1) and b == pytest.approx(-50 / 1023, rel=0.1)
    # it stopped once its encoders said 100 mm (the body's true path may be a fraction of a
    # pulse short of what they count); at 3x real time the robot backs 24 mm per real
    # second, so 6 mm is a quarter of a second late, which a loaded machine can make a
    # real-time run (a robot that never stopped would back on to the world's 200 mm)
    assert -truth.encoders[0] * MODEL.mm_per_pulse >= 100
    assert 100 - MODEL.mm_per_pulse < truth.distance_mm <= 106
    assert math.isclose(truth.heading, 0.0, abs_tol=1e-6)


def test_on_a_terminal_it_waits_for_enter_and_end_of_input_gives_up_before_anything_moves():
    import pty

    main, child = pty.openpty()
    with KheperaServer(load_world(WORLD), port=0, push_ms=25) as server:
        p = subprocess.Popen([sys.executable, "-m", "scarab", "calibrate", "--tcpip", f"127.0.0.1:{server.ports[0]}"],
                             stdin=child, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, text=True)
        os.close(child)
        try:
            os.write(main, b"\x04")  # Ctrl-D: the end of input, read once the prompt waits
            out, err = p.communicate(timeout=60)
        finally:
            os.close(main)
        moved = server.truth()[0].distance_mm
    assert (p.returncode, out, moved) == (130, "", 0.0)
    assert err == ("Put the robot facing a wall squarely, its front sensors 5 mm from it. It will back away slowly.\n"
                   "Press Enter to start (Ctrl-C to give up) \ngiven up: nothing moved\n")


def test_max_dist_fits_only_the_nearer_pairs():
    r = scarab("calibrate", "--sim", "worlds/calibration.yaml", "--max-dist", "30", "--sensors", "2")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[:2] == ["41 pairs in 12.5 s, distances 7.4 to 103.4 mm; fitted up to 30 mm",
                         "sensor 2: 10 pairs, readings 880 to 439 at 7.4 to 28.8 mm"]
