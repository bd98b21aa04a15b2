"""A motors value the robot cannot take is a runtime fault with its location, and the robot
stops, in the simulator and on a Khepera link alike (issue 9, items 13 and 14)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

DATA = Path(__file__).parent / "data" / "khepera"
sys.path.insert(0, str(DATA))
from fakerobot import FakeRobot  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ARENA = os.path.join(ROOT, "worlds", "arena.yaml")

#: drives at 2 speed units for two seconds, then computes a NaN for the left wheel
NAN_AT_2S = """name: m
signals:
  tick: {every: 500ms}
outputs:
  motors: "if tick >= 2.0 then {left: exp(1000.0) - exp(1000.0), right: 2.0} else {left: 2.0, right: 2.0}"
"""


def scarab(*args):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


def test_an_infinite_wheel_speed_is_a_runtime_error_and_the_robot_never_moves(tmp_path):
    spec = tmp_path / "inf.yaml"
    spec.write_text('name: m\noutputs:\n  motors: "{left: exp(1000.0), right: 0.0}"\n')
    r = scarab("run", str(spec), "--sim", ARENA, "--duration", "1")
    # expect: not an internal error, not a warning: the fault rule, located
    assert r.returncode == 0
    assert r.stderr.splitlines() == [
        f"{spec}:3:3: runtime error in 'output:motors' at t=0.000s: motors.left: wheel speed must be a "
        "finite number, not inf",
        "  note: 'output:motors' keeps its last value; robots are stopped until their motors fire again",
        "simulated 1.00 s in world 'arena' (seed 2)",
        "  robot: distance 0.000 m, collisions 0 (0.00 s in contact), final pose x=200.0 mm y=700.0 mm "
        "heading=0.0 deg",
        "run ended (duration) at t=1.000s: 0 input events, 0 outputs, 1 runtime errors"]
    assert r.stdout == ""


def test_a_nan_wheel_speed_stops_the_simulated_robot(tmp_path):
    spec = tmp_path / "nan.yaml"
    spec.write_text(NAN_AT_2S)
    r = scarab("run", str(spec), "--sim", ARENA, "--duration", "10")
    assert r.returncode == 0
    lines = r.stderr.splitlines()
    assert lines[0] == (f"{spec}:5:3: runtime error in 'output:motors' at t=2.000s: motors.left: wheel speed "
                        "must be a finite number, not nan")
    # expect: 1.5 s at 16 mm/s (from the first tick at 0.5 s), then stopped: not 0.157 m in 10 s
    assert "  robot: distance 0.024 m, collisions 0 (0.00 s in contact), final pose x=224.0 mm y=700.0 mm " \
           "heading=0.0 deg" in lines
    assert lines[-1] == "note: 'output:motors' failed 17 times"


def test_a_nan_wheel_speed_stops_a_khepera(tmp_path):
    spec = tmp_path / "nan.yaml"
    spec.write_text(NAN_AT_2S)
    with FakeRobot("tcp") as robot:
        port = robot.url.rsplit(":", 1)[1]
        r = scarab("run", str(spec), "--tcpip", f"127.0.0.1:{port}", "--poll", "0", "--duration", "3")
        cmds = robot.commands()
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines()[0] == (
        f"{spec}:5:3: runtime error in 'output:motors' at t=2.000s: motors.left: wheel speed must be a "
        "finite number, not nan")
    # expect: driven, then stopped at each fault (at 2, 2.5 and 3 s) and at the end of the run
    drives = [c for c in cmds if c.startswith("D")]
    assert drives[0] == "D,2,2" and drives[1:] == ["D,0,0"] * (len(drives) - 1) and len(drives) >= 3
