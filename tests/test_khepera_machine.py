"""The link's state machine on a virtual clock: no ports, no threads, no sleeps.

Each test plays the robot by hand: it feeds the machine bytes and times, and reads what
the machine wants written, the events it emits and the deadline it asks for.
``Scripted`` runs a machine against a scripted robot that answers after a fixed delay,
for the tests about pacing over many cycles.
"""
from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Callable

import pytest

from scarab.khepera.machine import LinkMachine

CFG = dict(poll_ms=100, reply_timeout_ms=50, silence_timeout_ms=200, retry_ms=300,
           eol="lf", max_speed=127, mm_per_pulse=0.08)


def machine(wanted=("infrared",), prefix="", speed=1.0, **cfg) -> LinkMachine:
    return LinkMachine(SimpleNamespace(**{**CFG, **cfg}), wanted, prefix, speed)


def sent(m: LinkMachine) -> list[str]:
    """The command lines the machine wants written now."""
    return m.take_output().decode("ascii").splitlines()


def started(wanted=("infrared",), **cfg) -> LinkMachine:
    """A machine whose port opened at t = 0 and whose G,0,0 was answered at t = 0.01."""
    m = machine(wanted, **cfg)
    m.opened(0.0)
    assert sent(m) == ["G,0,0"]
    m.receive(b"g\r\n", 0.01)
    return m


def reading(letter: str, values) -> bytes:
    return (letter + "," + ",".join(map(str, values)) + "\r\n").encode()


# -- replies ---------------------------------------------------------------------
def test_start_resets_the_counters_then_polls_the_wanted_sensors_one_at_a_time():
    m = started(("infrared", "wheels_mm"))
    # expect: right after g the first cycle asks N, and H only once n has come
    assert sent(m) == ["N"]
    m.receive(reading("n", [1] * 8), 0.02)
    assert sent(m) == ["H"]
    m.receive(b"h,10,20\r\n", 0.03)
    assert sent(m) == []
    m.take_events()
    assert m.timer() == pytest.approx(0.11)  # the next cycle: poll_ms after this one began
    m.handle_timer(0.11)
    assert sent(m) == ["N"]


def test_every_reading_becomes_its_input_event():
    wanted = ("infrared", "light", "wheels", "wheels_mm", "speed", "status")
    m = started(wanted, poll_ms=0, prefix="r1.")
    m.receive(reading("n", range(8)) + reading("o", [500] * 8) + b"h,1000,-250\r\n"
              + b"e,3,-3\r\n" + b"k,0,1,0,0,1,0\r\n", 0.02)
    events = m.take_events()
    assert [n for n, _ in events] == ["r1." + w for w in wanted]
    values = dict(events)
    assert values["r1.infrared"] == list(range(8)) and values["r1.light"] == [500] * 8
    assert values["r1.wheels"] == {"left": 1000, "right": -250}
    assert values["r1.wheels_mm"] == pytest.approx({"left": 80.0, "right": -20.0})
    assert values["r1.speed"] == {"left": 3, "right": -3}
    assert values["r1.status"] == {"left_target": 0, "left_mode": 1, "left_error": 0,
                                   "right_target": 0, "right_mode": 1, "right_error": 0}
    assert m.stats.unsolicited == 5  # pushed: nobody asked


def test_inputs_not_wanted_are_neither_polled_nor_emitted():
    m = started(("light",))
    assert sent(m) == ["O"]
    m.receive(reading("n", [1] * 8) + reading("o", [2] * 8), 0.02)
    assert m.take_events() == [("light", [2] * 8)]


def test_a_swap_of_plans_changes_what_is_polled_and_emitted_from_the_next_cycle():
    m = started(("infrared",))
    assert sent(m) == ["N"]
    m.want(("infrared", "wheels"), 0.015)
    # expect: the request in flight is answered as before; the next cycle asks H too
    m.receive(reading("n", [1] * 8), 0.02)
    assert sent(m) == []
    assert m.take_events() == [("infrared", [1] * 8)]
    m.handle_timer(0.11)
    assert sent(m) == ["N"]
    m.receive(reading("n", [2] * 8), 0.12)
    assert sent(m) == ["H"]
    m.receive(b"h,10,20\r\n", 0.13)
    assert m.take_events() == [("infrared", [2] * 8), ("wheels", {"left": 10, "right": 20})]
    m.want(("wheels",), 0.14)
    m.handle_timer(m.timer())
    assert sent(m) == ["H"]
    m.receive(reading("n", [3] * 8) + b"h,11,21\r\n", 0.22)
    # expect: a reading no longer wanted is not emitted
    assert m.take_events() == [("wheels", {"left": 11, "right": 21})]


def test_acknowledgements_and_stray_replies_are_counted_not_emitted():
    m = started(())
    m.receive(b"d\r\nb,5.02,5.01\r\nl\r\n", 0.02)
    assert m.take_events() == []
    assert (m.stats.replies, m.stats.unexpected) == (4, 3)  # g, then three nobody asked for


def test_banner_blank_lines_garbage_and_split_lines():
    m = machine()
    m.opened(0.0)
    sent(m)
    m.receive(b"Khepera II ROM 5.02\r\nK-Team\r\n\r\ng", 0.01)
    m.receive(b"\r\n", 0.011)
    assert sent(m) == ["N"]
    m.receive(b"\xff\xfejunk\r\nn,5,5,5", 0.02)
    m.receive(b",5,5,5,5,5\n", 0.021)
    st = m.stats
    assert (st.banner, st.blank, st.garbage, st.replies) == (2, 1, 1, 2)
    assert m.take_events() == [("infrared", [5] * 8)]


def test_z_answers_the_oldest_command_in_flight():
    m = started(())
    m.deliver({"left": 1, "right": 1}, None, 0.02)
    assert sent(m) == ["D,1,1"]
    m.deliver({"left": 2, "right": 2}, None, 0.03)
    assert sent(m) == []  # expect: one actuator command in flight, the next waits
    m.receive(b"z,Protocol error\r\n", 0.04)
    # expect: the z freed the D's slot, so the newest value goes out
    assert sent(m) == ["D,2,2"]
    assert (m.stats.rejected, m.stats.errors) == (1, 1)


def test_z_frees_the_request_when_it_is_older():
    m = started()
    assert sent(m) == ["N"]
    m.deliver({"left": 1, "right": 1}, None, 0.015)
    assert sent(m) == ["D,1,1"]
    m.receive(b"z,Protocol error\r\n", 0.02)
    assert m.timer() == pytest.approx(0.015 + 0.05)  # only the D's timeout is left
    m.handle_timer(0.11)  # the next poll cycle
    assert sent(m) == ["N"]


def test_a_lost_reply_is_counted_and_polling_goes_on():
    m = started()
    assert sent(m) == ["N"]
    assert m.timer() == 0.01 + 0.05
    assert not m.overdue(0.05) and m.overdue(0.01 + 0.05)
    m.handle_timer(0.01 + 0.05)  # expect: exactly at the deadline the reply is lost
    assert m.stats.lost == 1
    assert sent(m) == []  # the next cycle starts poll_ms after the last one began
    m.handle_timer(0.11)
    assert sent(m) == ["N"]
    assert m.stats.silences == 0 and m.up


def test_the_round_trip_is_reported_in_real_milliseconds():
    m = started(("infrared", "link"), speed=2.0)
    assert m.take_events() == [("link", {"connected": True, "latency_ms": 5.0, "errors": 0})]
    sent(m)
    m.receive(reading("n", [0] * 8), 0.03)  # 20 ms of a clock running twice as fast
    # expect: 0.8 * 5 + 0.2 * 10 = 6 ms moved by no more than 20 %: link does not fire
    assert [n for n, _ in m.take_events()] == ["infrared"]
    sent(m)
    m.handle_timer(0.11)
    sent(m)
    m.receive(reading("n", [0] * 8), 0.15)  # 0.8 * 6 + 0.2 * 20 = 8.8 ms: it does
    assert m.take_events()[-1] == ("link", {"connected": True, "latency_ms": 8.8, "errors": 0})


# -- actuators --------------------------------------------------------------------
def test_motors_are_rounded_clamped_and_sent_only_when_they_change():
    m = started((), max_speed=100)
    out = []
    for value in ({"left": 200, "right": -300}, {"left": 150, "right": -101},
                  {"left": 2.5, "right": -2.5}, {"left": 2.4, "right": -2.6}, {"left": 3, "right": -3}):
        m.deliver(value, None, 0.02)
        out += sent(m)
        m.receive(b"d\r\n", 0.03)
    assert out == ["D,100,-100", "D,3,-3", "D,2,-3", "D,3,-3"]


def test_each_led_is_sent_when_it_changes():
    m = started(())
    out = []
    for leds in ((True, False), (True, False), (True, True), (False, True)):
        m.deliver(None, leds, 0.02)
        while True:
            lines = sent(m)
            if not lines:
                break
            out += lines
            m.receive(b"l\r\n", 0.03)
    assert out == ["L,0,1", "L,1,0", "L,1,1", "L,0,0"]


def test_the_newest_motors_value_waits_for_the_unanswered_one():
    m = started(())
    for v in (1, 2, 3, 4):
        m.deliver({"left": v, "right": v}, None, 0.02)
    assert sent(m) == ["D,1,1"]
    m.handle_timer(0.07)  # D's reply is lost
    assert sent(m) == ["D,4,4"] and m.stats.lost == 1


def test_a_bad_motors_value_stops_the_motors_and_bad_leds_are_reported():
    m = started(())
    m.deliver({"left": 5, "right": 5}, None, 0.01)
    assert sent(m) == ["D,5,5"]
    m.receive(b"d\r\n", 0.015)
    m.deliver({"left": 1}, [True], 0.02)
    m.deliver({"left": math.inf, "right": 0}, None, 0.02)
    # expect: the robot does not drive on its last command: D,0,0 at once, like a fault
    assert sent(m) == ["D,0,0", "D,0,0"]
    assert m.take_warnings() == ["stopped the motors: motors value {'left': 1}: 'right'",
                                 "ignored leds value [True]: expected (Bool, Bool)",
                                 "stopped the motors: motors value {'left': inf, 'right': 0}: "
                                 "wheel speed must be a finite number, not inf"]
    assert m.stats.bad_outputs == 3
    m.deliver({"left": 5, "right": 5}, None, 0.03)  # the next good value drives again
    m.receive(b"d\r\nd\r\n", 0.035)
    assert sent(m) == ["D,5,5"]


def test_a_fault_stops_the_motors_and_the_next_value_drives_again():
    m = started(())
    m.deliver({"left": 5, "right": 5}, None, 0.02)
    assert sent(m) == ["D,5,5"]
    m.stop_motors(0.025)  # expect: at once, even with the D unanswered
    assert sent(m) == ["D,0,0"]
    m.receive(b"d\r\nd\r\n", 0.03)
    m.deliver({"left": 5, "right": 5}, None, 0.04)
    assert sent(m) == ["D,5,5"]
    assert m.stats.unexpected == 0 and m.stats.lost == 0


# -- failing safe ---------------------------------------------------------------
def test_silence_stops_the_motors_drops_the_port_and_reopens_it():
    m = started(("infrared", "link"))
    m.take_events()
    sent(m)  # N, never answered
    m.deliver({"left": 4, "right": 4}, None, 0.02)
    assert sent(m) == ["D,4,4"]
    t, links = 0.02, []
    while m.up:
        t = m.timer()
        m.handle_timer(t)
        sent(m)
        links += [v for _, v in m.take_events()]
    # expect: silent for silence_timeout_ms since the first unanswered command
    assert t == pytest.approx(0.01 + 0.2)
    assert not m.want_port and m.stats.silences == 1
    assert m.take_warnings() == ["link down: no reply for 200 ms"]
    # expect: N, D and the next cycle's N lost, then the silence: down
    assert [(v["connected"], v["errors"]) for v in links] == [
        (True, 1), (True, 2), (True, 3), (False, 4)]
    assert m.timer() == pytest.approx(t + 0.3)  # retry_ms
    m.handle_timer(t + 0.3)
    assert m.want_port and m.timer() is None  # open the port; wait for the attempt
    m.opened(t + 0.35)
    # expect: the stop again first (the robot may still run on D,4,4), then polls
    assert sent(m) == ["D,0,0", "N"]
    assert m.stats.reconnects == 1
    m.receive(b"d\r\n" + reading("n", [0] * 8), t + 0.36)
    assert m.take_events()[-1] == ("link", {"connected": True, "latency_ms": pytest.approx(10.0, abs=0.1),
                                            "errors": m.stats.errors})


def test_the_stop_at_link_down_is_sent_before_the_port_closes():
    m = started(())
    m.deliver({"left": 4, "right": 4}, None, 0.02)
    sent(m)
    m.handle_timer(0.25)
    assert sent(m) == ["D,0,0"] and not m.want_port


def test_motor_values_while_the_port_is_closed_are_dropped():
    m = started(())
    m.read_failed("the other end closed", 0.02)
    assert sent(m) == ["D,0,0"] and not m.up  # the stop, tried on the dying port
    m.deliver({"left": 7, "right": 7}, None, 0.03)
    assert sent(m) == []
    m.handle_timer(0.32)
    m.opened(0.33)
    assert sent(m) == ["D,0,0"]  # expect: stopped until the controller's next motors
    m.receive(b"d\r\n", 0.34)
    assert sent(m) == []
    m.deliver({"left": 7, "right": 7}, None, 0.35)
    assert sent(m) == ["D,7,7"]  # sent although equal to the one before the failure


def test_a_broken_port_is_a_disconnect():
    m = started(("infrared", "link"))
    m.take_events()
    assert sent(m) == ["N"]
    m.deliver({"left": 1, "right": 1}, None, 0.02)
    assert m.take_output() == b"D,1,1\n"
    sent_before = m.stats.sent
    m.write_failed("write to socket://x failed: [Errno 32] Broken pipe", 0.02)
    # expect: what could not be written is not counted; the stop is tried once more
    assert m.stats.sent == sent_before  # -1 for D,1,1, +1 for the D,0,0 queued
    assert m.take_output() == b"D,0,0\n"
    m.write_failed("again", 0.02)
    assert m.stats.sent == sent_before - 1
    assert (m.up, m.want_port, m.stats.disconnects) == (False, False, 1)
    assert m.take_warnings() == ["link down: write to socket://x failed: [Errno 32] Broken pipe"]
    assert m.take_events() == [("link", {"connected": False, "latency_ms": 10.0, "errors": 1})]


def test_a_failed_reopening_is_retried_after_retry_ms():
    m = started()
    m.read_failed("gone", 0.02)
    m.handle_timer(0.32)
    assert m.want_port
    m.open_failed(0.4)
    assert not m.want_port and m.timer() == pytest.approx(0.7)
    m.handle_timer(0.69)
    assert not m.want_port
    m.handle_timer(0.7)
    assert m.want_port


def test_unfinished_lines_are_dropped_on_reconnection():
    m = started()
    m.receive(b"n,1,2", 0.02)
    m.read_failed("gone", 0.03)
    m.handle_timer(0.33)
    m.opened(0.34)
    assert m.stats.partial == 1 and m.stats.errors == 2  # the partial and the disconnect


def test_push_mode_sends_no_requests_and_falls_silent_without_readings():
    m = started(("infrared",), poll_ms=0)
    assert sent(m) == []
    for k in range(3):
        m.receive(reading("n", [k] * 8), 0.1 + 0.1 * k)
    assert [v[0] for _, v in m.take_events()] == [0, 1, 2]
    assert m.timer() == pytest.approx(0.3 + 0.2)  # silence counts from the last reading
    m.handle_timer(0.5)
    assert m.take_warnings() == ["link down: no reply for 200 ms "
                                 "(with --poll 0 the robot must push its readings)"]


def test_events_left_after_a_failed_write_are_due_at_once():
    m = started(("infrared", "link"))
    m.take_events()
    sent(m)
    m.deliver({"left": 1, "right": 1}, None, 0.05)
    m.take_output()
    m.write_failed("broken", 0.05)
    # expect: deliver cannot return events, so the machine asks to be called now
    assert m.timer() == 0.05
    m.take_events()
    assert m.timer() == pytest.approx(0.35)


# -- closing ----------------------------------------------------------------------
def test_close_stops_the_polls_and_the_motors_and_waits_for_the_stop():
    m = started(("infrared",))
    assert sent(m) == ["N"]
    m.deliver(None, (True, True), 0.02)
    assert sent(m) == ["L,0,1"]
    m.begin_close()
    m.stop_motors(0.03)
    assert sent(m) == ["D,0,0"]
    m.receive(b"l\r\n" + reading("n", [1] * 8) + b"d\r\n", 0.04)
    # expect: no reading emitted, no LED nor poll after the stop; the stop acknowledged
    assert sent(m) == [] and m.take_events() == [] and m.stop_acked


def test_close_during_a_reconnect_reopens_only_to_stop_the_robot():
    m = started(())
    m.deliver({"left": 3, "right": 3}, None, 0.02)
    sent(m)
    m.read_failed("gone", 0.03)
    sent(m)
    m.handle_timer(0.33)
    assert m.want_port  # an attempt to reopen is under way when the run ends
    m.begin_close()
    m.opened(0.4)
    assert sent(m) == []  # expect: no G, no reconnection's stop of its own, no poll
    m.stop_motors(0.4)
    assert sent(m) == ["D,0,0"]
    assert m.stats.reconnects == 0
    m.receive(b"d\r\n", 0.41)
    assert m.stop_acked


# -- many cycles on a scripted robot -------------------------------------------------
class Scripted:
    """Runs a machine against a robot that answers each line after ``delay`` seconds.

    ``answer(line)`` gives the reply bytes (b"": none).  ``log`` keeps (t, line) of every
    command written; a virtual clock jumps from one deadline or reply to the next.
    """

    def __init__(self, m: LinkMachine, answer: Callable[[str], bytes], delay: float = 0.01) -> None:
        self.m, self.answer, self.delay = m, answer, delay
        self.log: list[tuple[float, str]] = []
        self.replies: list[tuple[float, bytes]] = []
        self.events: list[tuple[float, str, object]] = []
        self.t = 0.0
        m.opened(0.0)
        self._flush()

    def _flush(self) -> None:
        for line in sent(self.m):
            self.log.append((self.t, line))
            reply = self.answer(line)
            if reply:
                self.replies.append((self.t + self.delay, reply))
        self.events += [(self.t, n, v) for n, v in self.m.take_events()]

    def run(self, until: float) -> None:
        while True:
            due = self.m.timer()
            nxt = min([t for t, _ in self.replies] + ([due] if due is not None else []), default=None)
            if nxt is None or nxt > until:
                return
            self.t = max(self.t, nxt)
            if self.replies and self.replies[0][0] <= self.t:
                _, data = self.replies.pop(0)
                self.m.receive(data, self.t)
            else:
                self.m.handle_timer(self.t)
            self._flush()


def robot(line: str) -> bytes:
    letter = line[0]
    if letter in "NO":
        return reading(letter.lower(), [10] * 8)
    if letter in "HE":
        return reading(letter.lower(), [0, 0])
    return (letter.lower() + "\r\n").encode()


def test_a_cycle_starts_poll_ms_after_the_last_began_and_never_before_it_ended():
    s = Scripted(machine(("infrared", "light"), poll_ms=25), robot, delay=0.02)
    s.run(0.3)
    starts = [t for t, line in s.log if line == "N"]
    # expect: N and O take 40 ms, longer than poll_ms: each cycle starts when the last ends
    assert starts[:4] == pytest.approx([0.02, 0.06, 0.1, 0.14])
    assert all(a < b for (a, _), (b, _) in zip(s.log, s.log[1:]))  # one request at a time
    assert s.m.stats.lost == 0


def test_a_slow_cycle_leaves_no_backlog_and_a_fast_one_waits_for_poll_ms():
    s = Scripted(machine(("infrared",), poll_ms=100), robot, delay=0.01)
    s.run(0.5)
    assert [t for t, line in s.log if line == "N"] == pytest.approx([0.01, 0.11, 0.21, 0.31, 0.41])
    assert len(s.events) == 5


def test_a_robot_that_stops_answering_is_stopped_and_found_again():
    mute = {"on": False}

    def flaky(line: str) -> bytes:
        return b"" if mute["on"] else robot(line)

    s = Scripted(machine(("infrared", "link")), flaky)
    s.run(0.5)
    s.m.deliver({"left": 4, "right": 4}, None, s.t)
    s._flush()
    s.run(0.6)
    mute["on"] = True
    s.run(1.0)
    assert not s.m.want_port  # link down; the adapter closes the port
    mute["on"] = False
    s.run(1.3)  # no deadline while the port is closed but the retry's
    assert s.m.want_port and s.m.timer() is None
    s.t = 1.4
    s.m.opened(1.4)
    s._flush()
    s.run(1.6)
    after = [line for t, line in s.log if t >= 0.6 and line != "N"]
    assert after[:2] == ["D,0,0", "D,0,0"]
    links = [v["connected"] for _, n, v in s.events if n == "link"]
    assert [c for i, c in enumerate(links) if i == 0 or c != links[i - 1]] == [True, False, True]
