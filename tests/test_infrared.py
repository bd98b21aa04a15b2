"""The library's odometry, infrared and map modules against the report's numbers (3.4, 3.5, 3.7),
and the robot's figures reaching them from the profile and the options."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "data" / "khepera"))
from fakerobot import FakeRobot  # noqa: E402

AXLE = 53.0  # the robot model's (docs/sources.md)

ODOMETRY = """
    name: odo
    use: [odometry]
    outputs:
      pose: position
"""

LIBRARY = """
    name: lib
    use: [odometry, infrared, map]
    outputs:
      motors: "{left: 0, right: 0}"
      d: obstacle_distances
      seen: map(is_just, local_obstacles)
      now: current_obstacles
      n: points_count(obstacles)
"""


def wheels(*steps):
    """wheels_mm events, one per 0.1 s, each (left, right) travelled since the last."""
    out, left, right = [], 0.0, 0.0
    for i, (dl, dr) in enumerate(steps):
        left, right = left + dl, right + dr
        out.append((0.1 * (i + 1), "wheels_mm", {"left": left, "right": right}))
    return out


def poses(run_spec, events, constants=None):
    outputs, _ = run_spec(ODOMETRY, events)
    return [v for _, n, v in outputs if n == "pose"]


def test_odometry_follows_figure_3_2(run_spec):
    # 10 mm forward; a quarter turn to the left on the spot; 10 mm forward (correction 1's convention)
    quarter = AXLE * math.pi / 4  # each wheel's arc for a quarter turn about the centre
    got = poses(run_spec, wheels((10.0, 10.0), (-quarter, quarter), (10.0, 10.0)))
    want = [(10.0, 0.0, 0.0), (10.0, 0.0, math.pi / 2), (10.0, 10.0, math.pi / 2)]
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g == pytest.approx(w, abs=1e-12)


@pytest.mark.parametrize("left, right, steps", [(3.0, 5.0, 40), (8.0, -2.0, 25), (-4.0, -1.0, 60), (0.0, 6.0, 30)])
def test_odometry_on_an_arc_is_the_circle_of_its_closed_form(run_spec, left, right, steps):
    # constant wheel steps: a circle about a centre on the start's axle line, radius TR, angle (R - L) / axle a step
    got = poses(run_spec, wheels(*[(left, right)] * steps))[-1]
    theta = steps * (right - left) / AXLE
    tr = AXLE * (left + right) / (2 * (right - left))
    assert got == pytest.approx((tr * math.sin(theta), tr * (1 - math.cos(theta)), theta), abs=1e-9)


def test_odometry_straight_at_a_heading(run_spec):
    quarter = AXLE * math.pi / 4
    got = poses(run_spec, wheels((quarter, -quarter), (7.0, 7.0)))[-1]  # a quarter turn right, then 7 mm
    assert got == pytest.approx((0.0, -7.0, -math.pi / 2), abs=1e-12)


# ---- infrared (3.5): d = 50 - 0.05 r (the simulator's fit), r = 100, 200, ..., 800 -> d = 45, 40, ..., 10 mm;
# x = 35 cos g + d cos delta, y = 35 sin g + d sin delta, with g and delta of docs/sources.md, by hand:
#   0: 80 cos 68.4 = 29.4500, 80 sin 68.4 = 74.3821      1: 75 cos 44 = 53.9505, 75 sin 44 = 52.0994
#   2: 35 cos 13 + 35 = 69.1030, 35 sin 13 = 7.8733     3: 35 cos 13 + 30 = 64.1030, -7.8733
#   4: 60 cos 44 = 43.1604, -60 sin 44 = -41.6795        5: 55 cos 68.4 = 20.2469, -55 sin 68.4 = -51.1377
#   6: 35 cos 158 - 15 = -47.4514, -35 sin 158 = -13.1112   7: 35 cos 158 - 10 = -42.4514, 35 sin 158 = 13.1112
READINGS = [100, 200, 300, 400, 500, 600, 700, 800]
DISTANCES = [45.0, 40.0, 35.0, 30.0, 25.0, 20.0, 15.0, 10.0]
LOCAL = [(29.4500, 74.3821), (53.9505, 52.0994), (69.1030, 7.8733), (64.1030, -7.8733),
         (43.1604, -41.6795), (20.2469, -51.1377), (-47.4514, -13.1112), (-42.4514, 13.1112)]
SIM = {"ir_calibration": [{"kind": "Lin", "a": 50.0, "b": -0.05}] * 8, "ir_max_dist": 50.0}


def run_library(spec_file, events, constants):
    from scarab.compiler import compile_file
    from scarab.runtime.clock import VirtualClock
    from scarab.runtime.engine import Engine
    from scarab.runtime.program import Program
    from scarab.runtime.record import ScriptedSource

    program = Program(compile_file(spec_file(LIBRARY)).ir, constants={"": constants})
    last = {}
    Engine(program, [ScriptedSource(events, "e", program.inputs)], VirtualClock(),
           [lambda t, n, v: last.__setitem__(n, v)]).run()
    return last


def flat(points):
    return [c for p in points for c in p]


def test_each_sensors_obstacle_against_hand_computed_coordinates(spec_file):
    quarter = AXLE * math.pi / 4
    # at the start, then after a quarter turn left and 50 mm forward: at (0, 50) heading pi/2
    out = run_library(spec_file, [(0.1, "infrared", READINGS), (0.1, "wheels_mm", {"left": 0.0, "right": 0.0})],
                      SIM)
    assert out["d"] == pytest.approx(DISTANCES, abs=1e-12)
    assert out["seen"] == [True] * 8
    assert flat(out["now"]) == pytest.approx(flat(LOCAL), abs=5e-5)
    out = run_library(spec_file, [(0.1, "wheels_mm", {"left": -quarter, "right": quarter}),
                                  (0.2, "infrared", READINGS),
                                  (0.2, "wheels_mm", {"left": 50.0 - quarter, "right": 50.0 + quarter})], SIM)
    # rotated by pi/2 and moved to (0, 50): (x, y) -> (-y, 50 + x)
    assert flat(out["now"]) == pytest.approx(flat([(-y, 50.0 + x) for x, y in LOCAL]), abs=5e-5)
    # two readings' points: the first with the pose of the first (nothing seen then), then these
    assert out["n"] == 8


def test_nothing_seen_at_or_beyond_max_dist_and_a_disabled_sensor(spec_file):
    cal = [dict(c) for c in SIM["ir_calibration"]]
    cal[3] = {"kind": "Lin", "a": 100.0, "b": 0.0}  # --ir-3-lin-a 100 --ir-3-lin-b 0: 100 mm, always
    cal[6] = {"kind": "Exp", "a": 87.62, "b": -0.0066}  # the real robot's fit: 87.62 e^(-0.0066 * 700) = 0.8633
    readings = [0, 1000, 1000, 1000, 200, 200, 700, 0]  # 0 reads 50 mm: exactly the range, so nothing
    out = run_library(spec_file, [(0.1, "infrared", readings), (0.1, "wheels_mm", {"left": 0.0, "right": 0.0})],
                      {"ir_calibration": cal, "ir_max_dist": 40.0})
    assert out["d"] == pytest.approx([50.0, 0.0, 0.0, 100.0, 40.0, 40.0, 0.8633, 50.0], abs=5e-5)
    assert out["seen"] == [False, True, True, False, False, False, True, False]
    assert len(out["now"]) == 3


def test_the_map_starts_from_the_saved_map_and_adds_each_reading_once(spec_file):
    saved = [[1.0, 2.0], [3.0, 4.0]]
    events = []
    for k in range(5):  # the simulator's order at each refresh: infrared, then wheels_mm
        events += [(0.1 * k, "infrared", READINGS), (0.1 * k, "wheels_mm", {"left": 0.0, "right": 0.0})]
    out = run_library(spec_file, events, {**SIM, "saved_map": saved})
    assert out["n"] == 2 + 5 * 8


# ---- from the command line: the profile's and the options' figures reach the library ------------
def scarab(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def last(stdout: str, signal: str):
    return [json.loads(x)["value"] for x in stdout.splitlines() if json.loads(x)["signal"] == signal][-1]


FACING = """
# the robot 20 mm from a wall it faces (its edge 20 mm from the wall's surface)
name: facing
arena: {width: 400, height: 400}
seed: 1
robots:
  - start: {x: 345, y: 200, heading: 0}
"""


def test_the_ir_options_reach_the_library_in_the_simulator(tmp_path, spec_file):
    spec = spec_file(LIBRARY)
    world = tmp_path / "facing.yaml"
    world.write_text(FACING)
    out = {}
    for name, extra in (("sim", []), ("off", ["--ir-3-lin-a", "100", "--ir-3-lin-b", "0"]),
                        ("exp", ["--profile", "khepera"])):
        r = scarab("run", spec, "--sim", str(world), "--duration", "0.2", "--seed", "1", *extra)
        assert r.returncode == 0, r.stderr
        out[name] = r.stdout
    d, seen = last(out["sim"], "d"), last(out["sim"], "seen")
    # the simulator's linear model and the sim profile's fit are the same line: sensors 2 and 3 read 20 mm
    assert d[2] == pytest.approx(20.0, abs=2.0) and d[3] == pytest.approx(20.0, abs=2.0)
    assert seen[2:4] == [True, True] and seen[6:] == [False, False]
    assert last(out["off"], "d")[3] == 100.0 and last(out["off"], "seen")[3] is False
    assert last(out["off"], "d")[2] == d[2]
    # the khepera profile's exponential fit on the same readings: much nearer, trusted up to 40 mm
    r2 = round((50.0 - d[2]) / 0.05)
    assert last(out["exp"], "d")[2] == pytest.approx(87.62 * math.exp(-0.0066 * r2), rel=1e-6)


def test_the_ir_options_and_the_axle_reach_the_library_on_the_fake_robot(spec_file):
    spec = spec_file(LIBRARY.replace("n: points_count(obstacles)", "n: points_count(obstacles)\n      pose: position"))
    out = {}
    for name, extra in (("sim", []), ("off", ["--axle", "106", "--ir-3-lin-a", "100", "--ir-3-lin-b", "0"]),
                        ("exp", ["--profile", "khepera"])):
        with FakeRobot("tcp") as robot:
            robot.ir = [600] * 8  # 20 mm on the sim profile's fit
            port = robot.url.rsplit(":", 1)[1]
            proc = subprocess.Popen([sys.executable, "-m", "scarab", "run", spec, "--tcpip", f"127.0.0.1:{port}",
                                     "--poll", "20", "--duration", "1", *extra], cwd=ROOT, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            robot.wait_for(lambda c: "G,0,0" in c)
            robot.counters = [-1000, 1000]  # each wheel 80 mm: a turn of 160 / axle
            stdout, stderr = proc.communicate(timeout=60)
        assert proc.returncode == 0, stderr
        out[name] = stdout
    assert last(out["sim"], "d") == pytest.approx([20.0] * 8)
    assert last(out["sim"], "seen") == [True] * 8
    assert last(out["off"], "d") == pytest.approx([20.0] * 3 + [100.0] + [20.0] * 4)
    assert last(out["off"], "seen") == [True] * 3 + [False] + [True] * 4
    assert len(last(out["off"], "now")) == 7
    assert last(out["sim"], "pose")[2] == pytest.approx(160.0 / 53.0, rel=1e-12)
    assert last(out["off"], "pose")[2] == pytest.approx(160.0 / 106.0, rel=1e-12)
    assert last(out["exp"], "d") == pytest.approx([87.62 * math.exp(-0.0066 * 600)] * 8, rel=1e-9)
