"""``rfc2217://``: a robot behind a networked serial server (RFC 2217, telnet COM control).

The server is pyserial's PortManager on loopback in front of the fake robot's
pseudo-terminal (tests/data/khepera/rfc2217bridge.py). rfc2217 ports have no descriptor
the engine can wait on, so the link runs with its reader thread.
"""
from __future__ import annotations

import sys
import threading
from pathlib import Path

DATA = Path(__file__).parent / "data" / "khepera"
sys.path.insert(0, str(DATA))
from fakerobot import FakeRobot  # noqa: E402
from helpers import WallAvoider  # noqa: E402
from rfc2217bridge import Rfc2217Bridge  # noqa: E402

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource  # noqa: E402
from scarab.runtime.clock import WallClock  # noqa: E402
from scarab.runtime.engine import Engine  # noqa: E402


def test_a_run_over_rfc2217_polls_drives_and_stops_the_robot():
    with FakeRobot("pty") as robot, Rfc2217Bridge(robot.url) as bridge:
        robot.ir = [0, 0, 900, 900, 0, 0, 0, 0]
        config = RobotConfig(port=bridge.url, poll_ms=30, reply_timeout_ms=500,
                             silence_timeout_ms=2000, stop_wait_ms=300, connect_timeout_ms=2000)
        src = KheperaSource(config)
        engine = Engine(WallAvoider(), [src], WallClock())
        done = threading.Timer(0.8, engine.request_stop, ("enough",))
        done.start()
        summary = engine.run(5.0)
        cmds = robot.commands()
    # expect: the reset, readings polled and taken, the turn sent once, the stop last
    assert summary.reason == "enough"
    assert cmds[:3] == ["G,0,0", "N", "D,-2,2"]
    assert cmds.count("N") >= 5 and cmds.count("D,-2,2") == 1
    assert cmds[-1] == "D,0,0"
    assert summary.events >= 5 and src.stats.errors == 0
    # expect: the client really negotiated the serial settings through the server
    assert any("9600" in line for line in bridge.negotiated), bridge.negotiated
    # expect: no descriptor to wait on, so the link ran with its reader thread
    assert src._threaded
