"""The Khepera link inside a real Engine: whatever ends a run, the robot gets D,0,0.

Ctrl-C and SIGTERM go to a real child process (tests/data/khepera/run_child.py); the
fake robot is on a pty or on loopback TCP.
"""
from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data" / "khepera"
sys.path.insert(0, str(DATA))
from fakerobot import FakeRobot  # noqa: E402
from helpers import NoDescriptor, Several, WallAvoider  # noqa: E402

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource, _open_transport  # noqa: E402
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


@pytest.mark.parametrize("kind", ["pty", "tcp", "tcp-thread", "loop"])
def test_only_a_port_without_a_descriptor_gets_a_reader_thread(kind):
    with FakeRobot("tcp" if kind == "loop" else kind.partition("-")[0]) as robot:
        before = set(threading.enumerate())
        extra: list[set[str]] = []

        def look(n: int) -> None:
            extra.append({t.name for t in set(threading.enumerate()) - before})

        opener = (lambda c: NoDescriptor(_open_transport(c))) if kind == "tcp-thread" else None
        url = "loop://" if kind == "loop" else robot.url
        src = KheperaSource(RobotConfig(port=url, **FAST), transport=opener)
        if kind == "loop":
            # loop:// echoes our commands, never a reading: look once the run has begun
            program = WallAvoider()
            program.inputs = {}
            timer = threading.Timer(0.15, lambda: look(0))
            timer.start()
            Engine(program, [src], WallClock()).run(0.3)
            timer.join()
        else:
            Engine(WallAvoider(on_reading=look), [src], WallClock()).run(0.3)
    assert extra
    if kind in ("pty", "tcp"):
        # expect: readings went through the engine's own select, no thread was started
        assert all(names == set() for names in extra)
        assert src.stats.replies >= 5
    else:
        assert all(src.name in names for names in extra)  # the reader thread
    assert src.waitables() == ()  # closed


def test_two_robots_keep_running_while_one_is_reconnecting():
    with FakeRobot("pty") as one, FakeRobot("tcp") as two:
        opens: list[float] = []

        def slow_open(config):
            opens.append(time.monotonic())
            if len(opens) > 1:
                time.sleep(0.5)  # reopening takes its time (a TCP connect to a far robot)
            return _open_transport(config)

        readings: list[float] = []
        sources = [KheperaSource(RobotConfig(port=one.url, **FAST), robot="r1"),
                   KheperaSource(RobotConfig(port=two.url, **FAST), robot="r2",
                                 transport=slow_open)]
        program = Several(WallAvoider("r1", on_reading=lambda n: readings.append(time.monotonic())),
                          WallAvoider("r2"))
        two.mute = True  # r2 never answers: silence, link down, reopening, again
        Engine(program, sources, WallClock()).run(1.6)
        c1 = one.commands()
    assert len(opens) >= 3  # at least one slow reopening ran its whole course in the run
    assert sources[1].stats.silences >= 1 and sources[1].stats.reconnects >= 1
    # expect: r1 was polled every 20 ms all along; a reopening in the engine's thread
    # would have stopped it for half a second
    gaps = [b - a for a, b in zip(readings, readings[1:])]
    assert len(readings) > 30 and max(gaps) < 0.25
    assert c1[0] == "G,0,0" and c1[-1] == "D,0,0"
    assert sources[0].stats.errors == 0


def test_a_reply_that_came_while_the_controller_was_busy_is_not_lost():
    class Slow(WallAvoider):
        def __init__(self) -> None:
            super().__init__()
            self.inputs = {"infrared": "List Int", "wheels": "{left: Int, right: Int}"}
            self.wheels = 0

        def push(self, name, value, now):
            if name == "wheels":
                self.wheels += 1
                return []
            time.sleep(0.15)  # longer than the reply timeout: H's answer waits in the port
            return super().push(name, value, now)

    with FakeRobot("tcp") as robot:
        src = KheperaSource(RobotConfig(port=robot.url, **{**FAST, "silence_timeout_ms": 1000}))
        program = Slow()
        Engine(program, [src], WallClock()).run(1.0)
    assert program.readings >= 3 and program.wheels >= 3
    # expect: the link read what had come before declaring a reply lost
    assert src.stats.lost == 0 and src.stats.errors == 0
