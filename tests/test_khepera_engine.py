"""The Khepera link inside a real Engine: whatever ends a run, the robot gets D,0,0.

Ctrl-C and SIGTERM go to a real child process (tests/data/khepera/run_child.py); the
fake robot is on a pty or on loopback TCP.
"""
from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data" / "khepera"
sys.path.insert(0, str(DATA))
from fakerobot import FakeRobot  # noqa: E402
from helpers import Several, WallAvoider  # noqa: E402

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource  # noqa: E402
from scarab.runtime.clock import WallClock  # noqa: E402
from scarab.runtime.engine import Engine  # noqa: E402

FAST = dict(poll_ms=20, reply_timeout_ms=100, silence_timeout_ms=300, retry_ms=50,
            stop_wait_ms=200, connect_timeout_ms=0)


def child(url: str, mode: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, str(DATA / "run_child.py"), url, mode],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    assert line == "running\n", proc.stderr.read()
    return proc


@pytest.mark.parametrize("kind", ["pty", "tcp"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_run_with_the_motors_stopped(kind, sig):
    with FakeRobot(kind) as robot:
        proc = child(robot.url, "forever")
        robot.wait_for(lambda c: "D,2,2" in c)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=10)
        cmds = robot.commands()
    # expect: started with the reset, drove forward, and the last word was the stop
    assert cmds[:3] == ["G,0,0", "N", "D,2,2"]
    assert cmds[-1] == "D,0,0"
    if sig == signal.SIGTERM:
        assert proc.returncode == 128 + signal.SIGTERM
    else:
        assert proc.returncode != 0 and "KeyboardInterrupt" in err


def test_an_exception_in_the_controller_process_stops_the_motors():
    with FakeRobot("tcp") as robot:
        robot.ir = [0, 0, 900, 900, 0, 0, 0, 0]
        proc = child(robot.url, "raise")
        out, err = proc.communicate(timeout=10)
        cmds = robot.commands()
    assert proc.returncode == 1
    assert err.strip().splitlines()[-1] == "RuntimeError: controller bug"
    assert cmds[:3] == ["G,0,0", "N", "D,-2,2"]
    assert cmds[-1] == "D,0,0"


@pytest.mark.parametrize("kind", ["pty", "tcp"])
def test_the_end_of_the_duration_stops_the_motors(kind):
    with FakeRobot(kind) as robot:
        src = KheperaSource(RobotConfig(port=robot.url, **FAST))
        summary = Engine(WallAvoider(), [src], WallClock()).run(0.3)
        cmds = robot.commands()
    assert summary.reason == "duration"
    assert cmds[:3] == ["G,0,0", "N", "D,2,2"]
    assert cmds[-1] == "D,0,0" and cmds.count("D,2,2") == 1  # sent once: it never changed


def test_an_exception_in_the_engine_thread_stops_the_motors():
    with FakeRobot("pty") as robot:
        src = KheperaSource(RobotConfig(port=robot.url, **FAST))
        with pytest.raises(RuntimeError, match="controller bug"):
            Engine(WallAvoider(fail_after=3), [src], WallClock()).run(5.0)
        cmds = robot.commands()
    assert cmds[-1] == "D,0,0"


def test_two_robots_are_driven_by_one_program_in_one_run():
    with FakeRobot("pty") as one, FakeRobot("tcp") as two:
        two.ir = [0, 0, 900, 900, 0, 0, 0, 0]  # r2 sees a wall: it turns
        sources = [KheperaSource(RobotConfig(port=one.url, **FAST), robot="r1"),
                   KheperaSource(RobotConfig(port=two.url, **FAST), robot="r2")]
        program = Several(WallAvoider("r1"), WallAvoider("r2"))
        outputs = []
        summary = Engine(program, sources, WallClock(),
                         sinks=[lambda t, n, v: outputs.append(n)]).run(0.4)
        c1, c2 = one.commands(), two.commands()
    assert summary.reason == "duration"
    assert c1[:3] == ["G,0,0", "N", "D,2,2"] and c1[-1] == "D,0,0"
    assert c2[:3] == ["G,0,0", "N", "D,-2,2"] and c2[-1] == "D,0,0"
    assert "D,-2,2" not in c1 and "D,2,2" not in c2
    assert set(outputs) == {"r1.motors", "r2.motors"}
