"""KheperaSource against a scripted fake robot on a real pty and on loopback TCP.

Each link runs inside a real Engine (``helpers.Driven``).  On a pty and on TCP the
port has a descriptor and the link runs in the engine's thread; ``tcp-thread`` hides
the descriptor (``helpers.NoDescriptor``), so the same tests cover the reader-thread
path that ``loop://`` and ``rfc2217://`` take.
"""
from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "data" / "khepera"))
from fakerobot import FakeRobot  # noqa: E402
from helpers import Driven, NoDescriptor, RecordingBus, wait_until  # noqa: E402

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource, _open_transport  # noqa: E402
from scarab.khepera.transport import LinkError  # noqa: E402

KINDS = ["pty", "tcp", "tcp-thread"]
FAST = dict(poll_ms=20, reply_timeout_ms=100, silence_timeout_ms=250, retry_ms=50,
            stop_wait_ms=200, connect_timeout_ms=0)


def link(robot: FakeRobot, wanted=("infrared",), name=None, **cfg) -> tuple[Driven, RecordingBus]:
    threaded = getattr(robot, "threaded", False)
    opener = (lambda c: NoDescriptor(_open_transport(c))) if threaded else None
    src = KheperaSource(RobotConfig(port=robot.url, **{**FAST, **cfg}), robot=name,
                        transport=opener)
    driven = Driven(src, wanted)
    assert src._threaded == threaded
    return driven, driven.bus


@pytest.fixture(params=KINDS)
def robot(request):
    kind, _, thread = request.param.partition("-")
    with FakeRobot(kind) as r:
        r.threaded = bool(thread)
        yield r


def test_start_resets_counters_then_polls_only_the_wanted_sensors(robot):
    src, bus = link(robot, wanted=("infrared", "wheels_mm"))
    cmds = robot.wait_for(lambda c: len(c) >= 7)
    src.close("done")
    # expect: the reset first, then N and H in turn, one request at a time, never O/E/K
    assert cmds[:7] == ["G,0,0", "N", "H", "N", "H", "N", "H"]
    assert robot.commands()[-1] == "D,0,0"
    assert not {"O", "E", "K"} & set(robot.commands())


def test_readings_have_the_robot_io_shapes(robot):
    robot.ir = [1, 2, 3, 4, 5, 6, 7, 1023]
    robot.light = [500, 499, 3, 2, 1, 0, 10, 20]
    robot.counters = [0, 0]
    robot.hook = lambda line: b"h,1000,-250\r\n" if line == "H" else None
    wanted = ("infrared", "light", "wheels", "wheels_mm", "speed", "status")
    src, bus = link(robot, wanted=["r1." + w for w in wanted] + ["infrared"], name="r1",
                    mm_per_pulse=0.08)
    bus.wait_for(lambda b: all(b.values("r1." + w) for w in wanted))
    src.close("done")
    assert bus.values("r1.infrared")[0] == [1, 2, 3, 4, 5, 6, 7, 1023]
    assert bus.values("r1.light")[0] == [500, 499, 3, 2, 1, 0, 10, 20]
    assert bus.values("r1.wheels")[0] == {"left": 1000, "right": -250}
    assert bus.values("r1.wheels_mm")[0] == pytest.approx({"left": 80.0, "right": -20.0})
    assert bus.values("r1.speed")[0] == {"left": 0, "right": 0}
    assert bus.values("r1.status")[0] == {"left_target": 0, "left_mode": 1, "left_error": 0,
                                          "right_target": 0, "right_mode": 1, "right_error": 0}
    assert {n for _, n, _ in bus.posts} == {"r1." + w for w in wanted}


def test_push_mode_sends_no_requests_and_takes_pushed_readings(robot):
    src, bus = link(robot, poll_ms=0)
    robot.wait_for(lambda c: c == ["G,0,0"])
    for i in range(3):
        robot.send(f"n,{i},0,0,0,0,0,0,0\r\n".encode())
    bus.wait_for(lambda b: len(b.values("infrared")) == 3)
    src.close("done")
    assert [v[0] for v in bus.values("infrared")] == [0, 1, 2]
    assert robot.commands() == ["G,0,0", "D,0,0"]
    assert src.stats.unsolicited == 3


def test_banner_blank_lines_endings_garbage_and_split_replies_are_tolerated(robot):
    state = {"n": 0}

    def hook(line):
        if line != "N":
            return None
        state["n"] += 1
        if state["n"] == 1:
            # the reply in three pieces, LF only, after a blank line and garbage bytes
            robot.send(b"\r\n\xff\xfe\x00junk\r\n")
            robot.send(b"n,5,5,5")
            time.sleep(0.01)
            robot.send(b",5,5,5,5")
            time.sleep(0.01)
            return b",5\n"
        if state["n"] == 2:
            return b"n,6,6,6,6,6,6,6,6\r"  # CR only
        return None

    def with_banner(line):
        if line == "G,0,0":  # the robot was switched on just now: its banner comes first
            return b"Khepera II ROM 5.02\r\nK-Team S.A.\r\ng\r\n"
        return hook(line)

    robot.hook = with_banner
    src, bus = link(robot, wanted=("infrared", "link"))
    bus.wait_for(lambda b: len(b.values("infrared")) >= 3)
    src.close("done")
    assert [v[0] for v in bus.values("infrared")[:3]] == [5, 6, 10]
    st = src.stats
    assert (st.banner, st.blank, st.garbage, st.overflow, st.errors) == (2, 1, 1, 0, 1)
    links = bus.values("link")
    assert [(v["connected"], v["errors"]) for v in links][:2] == [(True, 0), (True, 1)]


def test_z_errors_and_lost_replies_are_counted_and_polling_goes_on(robot):
    state = {"n": 0}

    def hook(line):
        if line == "N":
            state["n"] += 1
            if state["n"] == 1:
                return b"z,Protocol error\r\n"
            if state["n"] == 2:
                return b""  # this reply never comes
        return None

    robot.hook = hook
    # timeouts with room to spare: on a loaded machine a late reply must not count as lost
    src, bus = link(robot, reply_timeout_ms=400, silence_timeout_ms=2000)
    bus.wait_for(lambda b: len(b.values("infrared")) >= 2)
    src.close("done")
    assert (src.stats.rejected, src.stats.lost) == (1, 1)
    assert src.stats.silences == 0 and src.stats.reconnects == 0
    assert robot.commands()[:5] == ["G,0,0", "N", "N", "N", "N"]


def test_a_megabyte_without_newline_does_not_grow_the_buffer(robot):
    src, bus = link(robot, poll_ms=0, silence_timeout_ms=5000)
    wait_until(lambda: src.stats.replies == 1)  # the g, so it is not lost in the garbage
    for _ in range(16):
        robot.send(b"x" * 65536)
    robot.send(b"\r\nn,7,7,7,7,7,7,7,7\r\n")
    bus.wait_for(lambda b: b.values("infrared"), timeout=10)
    assert src.machine.splitter.buffered == 0
    src.close("done")
    assert src.stats.overflow == 1
    assert bus.values("infrared") == [[7] * 8]


def test_motors_are_clamped_rounded_and_sent_only_when_they_change(robot):
    src, bus = link(robot, wanted=(), max_speed=100)
    robot.wait_for(lambda c: c == ["G,0,0"])
    seq = [{"left": 200, "right": -300}, {"left": 150, "right": -101}, {"left": 2.5, "right": -2.5},
           {"left": 2.4, "right": -2.6}, {"left": 3, "right": -3}]
    for m in seq:
        src.deliver(0.0, {"motors": m})
        time.sleep(0.03)  # let each D be answered, so none is coalesced
    src.deliver(0.0, {"leds": (True, False)})
    time.sleep(0.03)
    src.deliver(0.0, {"leds": (True, True), "other.motors": {"left": 9, "right": 9}})
    robot.wait_for(lambda c: "L,1,1" in c)
    src.close("done")
    assert robot.commands() == ["G,0,0", "D,100,-100", "D,3,-3", "D,2,-3", "D,3,-3",
                                "L,0,1", "L,1,0", "L,1,1", "D,0,0"]


def test_a_bad_motors_value_stops_the_motors(robot):
    src, bus = link(robot, wanted=())
    robot.wait_for(lambda c: c == ["G,0,0"])
    src.deliver(0.0, {"motors": {"left": 1}, "leds": [True]})
    robot.wait_for(lambda c: "D,0,0" in c)
    src.close("done")
    assert bus.warnings == [
        f"khepera:{robot.url}: stopped the motors: motors value {{'left': 1}}: 'right'",
        f"khepera:{robot.url}: ignored leds value [True]: expected (Bool, Bool)",
    ]
    assert robot.commands() == ["G,0,0", "D,0,0", "D,0,0"]


def test_motor_commands_wait_for_the_robot_and_the_newest_wins(robot):
    robot.hook = lambda line: b"" if line.startswith("D") else None  # D is never answered
    src, bus = link(robot, wanted=(), reply_timeout_ms=150, silence_timeout_ms=2000)
    robot.wait_for(lambda c: c == ["G,0,0"])
    for v in (1, 2, 3, 4):
        src.deliver(0.0, {"motors": {"left": v, "right": v}})
    time.sleep(0.05)
    assert robot.commands() == ["G,0,0", "D,1,1"]  # expect: one D in flight, the rest wait
    robot.wait_for(lambda c: len(c) == 3, timeout=2)
    src.close("done")
    assert robot.commands()[:3] == ["G,0,0", "D,1,1", "D,4,4"]
    assert src.stats.lost >= 1


def test_fault_stops_the_motors_and_the_next_value_drives_again(robot):
    src, bus = link(robot, wanted=())
    robot.wait_for(lambda c: c == ["G,0,0"])
    src.deliver(0.0, {"motors": {"left": 5, "right": 5}})
    robot.wait_for(lambda c: "D,5,5" in c)
    src.fault(0.0, "spec.yaml:3:5: division by zero")
    robot.wait_for(lambda c: c[-1] == "D,0,0")
    time.sleep(0.03)
    src.deliver(0.0, {"motors": {"left": 5, "right": 5}})
    robot.wait_for(lambda c: c.count("D,5,5") == 2)
    src.close("done")
    assert robot.commands() == ["G,0,0", "D,5,5", "D,0,0", "D,5,5", "D,0,0"]


def test_silence_stops_the_motors_marks_the_link_down_and_reconnects(robot):
    src, bus = link(robot, wanted=("infrared", "link"))
    src.deliver(0.0, {"motors": {"left": 4, "right": 4}})
    bus.wait_for(lambda b: b.values("link") and b.values("link")[-1]["connected"])
    robot.wait_for(lambda c: "D,4,4" in c)
    n_mute = len(robot.commands())
    robot.mute = True
    bus.wait_for(lambda b: not b.values("link")[-1]["connected"])
    robot.mute = False
    bus.wait_for(lambda b: b.values("link")[-1]["connected"])
    src.close("done")
    after = robot.commands()[n_mute:-1]
    # expect: only polls until the silence stops the motors; D,0,0 again after reopening
    assert [c for c in after if c != "N"][:2] == ["D,0,0", "D,0,0"]
    states = [v["connected"] for v in bus.values("link")]
    changes = [c for i, c in enumerate(states) if i == 0 or c != states[i - 1]]
    assert changes == [True, False, True]  # errors grow meanwhile: lost replies, the silence
    assert src.stats.silences >= 1 and src.stats.reconnects >= 1
    assert any("link down: no reply for 250 ms" in w for w in bus.warnings)


def test_a_dropped_tcp_connection_is_reopened():
    with FakeRobot("tcp") as robot:
        src, bus = link(robot, wanted=("infrared", "link"))
        bus.wait_for(lambda b: b.values("infrared"))
        robot.drop()
        bus.wait_for(lambda b: any(not v["connected"] for v in b.values("link")))
        bus.wait_for(lambda b: b.values("link")[-1]["connected"])
        src.close("done")
        assert robot.connections >= 2
        assert src.stats.disconnects + src.stats.silences >= 1
        assert robot.commands()[-1] == "D,0,0"


def test_close_while_the_link_is_down_reopens_to_stop_the_motors():
    with FakeRobot("tcp") as robot:
        src, bus = link(robot, wanted=("infrared", "link"), retry_ms=10_000)
        bus.wait_for(lambda b: b.values("infrared"))
        robot.mute = True
        bus.wait_for(lambda b: b.values("link") and not b.values("link")[-1]["connected"])
        robot.wait_for(lambda c: c[-1] == "D,0,0")  # the silence's stop
        robot.mute = False
        n = len(robot.commands())
        src.close("interrupted")
        robot.wait_for(lambda c: len(c) > n)
        assert robot.commands()[n:] == ["D,0,0"]


def test_the_first_connection_failing_names_the_port():
    with FakeRobot("tcp") as robot:
        url = robot.url
    src = KheperaSource(RobotConfig(port=url, **FAST))
    with pytest.raises(OSError) as e:
        src.open(RecordingBus(), frozenset())
    assert str(e.value) == (f"khepera:{url}: cannot open {url}: Could not open port "
                            f"{url}: [Errno 111] Connection refused")


def test_a_loop_url_without_a_descriptor_works_through_pyserial():
    # loop:// echoes our own commands back: upper-case lines, never replies
    src = KheperaSource(RobotConfig(port="loop://", **{**FAST, "poll_ms": 0}))
    bus = RecordingBus()
    src.open(bus, frozenset(["infrared"]))
    wait_until(lambda: src.stats.banner == 1)  # "G,0,0" came back
    src.close("done")
    assert (src.stats.sent, src.stats.banner, src.stats.replies) == (2, 2, 0)


def test_a_crash_in_the_reader_stops_the_motors_and_the_run(robot):
    src, bus = link(robot, wanted=("infrared",))
    bus.wait_for(lambda b: b.values("infrared"))

    def broken(letter, values):
        raise KeyError("boom")

    src.source.machine._post_reading = broken
    robot.wait_for(lambda c: c[-1] == "D,0,0")
    src.join()  # expect: the run ends by itself
    if robot.threaded:
        # the reader thread stops the motors, then asks the engine to stop
        src.close("done")
        assert bus.stopped == f"khepera:{robot.url}: reader failed: 'boom'"
        assert bus.warnings[-1] == f"khepera:{robot.url}: reader failed: KeyError: 'boom'"
    else:
        # in the engine's thread the error ends the run like any other: close stops
        with pytest.raises(KeyError, match="boom"):
            src.close("done")
        assert src.summary is None and bus.stopped is None
    assert robot.commands()[-1] == "D,0,0"


def test_push_mode_without_pushed_readings_says_so(robot):
    src, bus = link(robot, poll_ms=0, wanted=("infrared", "link"))
    bus.wait_for(lambda b: any(not v["connected"] for v in b.values("link")))
    src.close("done")
    # expect: g answered the reset (connected), then no reading came: link down
    assert [(v["connected"], v["errors"]) for v in bus.values("link")][:2] == [(True, 0), (False, 1)]
    assert bus.warnings[0] == (f"khepera:{robot.url}: link down: no reply for 250 ms "
                               "(with --poll 0 the robot must push its readings)")


def test_a_connection_dropped_while_a_reply_is_owed_is_reopened_after_retry_ms():
    # the engine was waiting for this request's timeout (2 s away) when the port broke:
    # the link must make it ask again, or the reconnection waits for that old deadline
    with FakeRobot("tcp") as robot:
        src, bus = link(robot, reply_timeout_ms=2000, silence_timeout_ms=5000, retry_ms=50)
        bus.wait_for(lambda b: b.values("infrared"))
        robot.mute = True
        n = len(robot.commands())
        robot.wait_for(lambda c: len(c) > n)  # a poll is out, unanswered
        time.sleep(0.02)
        robot.mute = False
        t0 = time.monotonic()
        robot.drop()
        wait_until(lambda: robot.connections >= 2, timeout=5)
        elapsed = time.monotonic() - t0
        bus.wait_for(lambda b: len(b.values("infrared")) >= 2)
        src.close("done")
    assert src.stats.disconnects == 1 and src.stats.reconnects == 1
    assert elapsed < 0.5


def test_close_during_a_slow_reopening_uses_that_port_to_stop_the_robot():
    with FakeRobot("tcp") as robot:
        started = threading.Event()

        def slow_open(config):
            if robot.connections >= 1:  # reopening: a connect that takes its time
                started.set()
                time.sleep(0.3)
            return _open_transport(config)

        src = KheperaSource(RobotConfig(port=robot.url, **FAST), transport=slow_open)
        driven = Driven(src, ["infrared", "link"])
        bus = driven.bus
        bus.wait_for(lambda b: b.values("infrared"))
        robot.mute = True
        bus.wait_for(lambda b: b.values("link") and not b.values("link")[-1]["connected"])
        assert started.wait(2)
        robot.mute = False
        n = len(robot.commands())
        driven.close("interrupted")
        cmds = robot.commands()[n:]
        connections = robot.connections
    # expect: close waited for the attempt in flight and stopped the robot on it, once
    assert cmds == ["D,0,0"]
    assert connections == 2
    assert src.stats.reconnects == 0  # the run had ended: the port served only the stop


class FailingWrites:
    """A transport whose writes fail once ``fail`` is set, as a port that broke would."""

    def __init__(self, inner) -> None:
        self.inner, self.fail = inner, False

    def fileno(self):
        return self.inner.fileno()

    def read_ready(self):
        return self.inner.read_ready()

    def write(self, data: bytes) -> None:
        if self.fail:
            raise LinkError("write to the robot failed: boom")
        self.inner.write(data)

    def close(self) -> None:
        self.inner.close()


def test_a_write_that_fails_in_deliver_takes_the_link_down_at_once():
    # push mode, a silence 30 s away and no retry soon: only the failed write itself
    # can take the link down before the run ends
    with FakeRobot("tcp") as robot:
        ports = []

        def opener(config):
            ports.append(FailingWrites(_open_transport(config)))
            return ports[-1]

        cfg = {**FAST, "poll_ms": 0, "silence_timeout_ms": 30_000, "retry_ms": 60_000}
        src = KheperaSource(RobotConfig(port=robot.url, **cfg), transport=opener)
        driven = Driven(src, ["link"])
        bus = driven.bus
        bus.wait_for(lambda b: b.values("link"))  # g answered: connected
        ports[0].fail = True
        driven.deliver(0.0, {"motors": {"left": 3, "right": 3}})
        # expect: the link event comes now, not at the silence or the retry
        bus.wait_for(lambda b: not b.values("link")[-1]["connected"], timeout=10)
        driven.close("done")
    assert bus.warnings == [f"khepera:{robot.url}: link down: write to the robot failed: boom"]
    assert (src.stats.disconnects, src.stats.reconnects) == (1, 0)
    # expect: neither D,3,3 nor the stop on the broken port counted as sent; close
    # reopened the port once for the stop
    assert robot.commands() == ["G,0,0", "D,0,0"] and src.stats.sent == 2
