"""The Khepera link's logic as a state machine: bytes and times in; bytes, events, deadlines out.

Sans-I/O, in the manner of h11 and wsproto: a :class:`LinkMachine` never touches a port,
a clock or a thread.  Whoever drives it (``link.py``, or a test on a virtual clock) tells
it what happened, always with the clock's time ``now``:

* ``opened(now)`` / ``open_failed(now)``: the port opened, or an attempt to reopen it failed;
* ``receive(data, now)``: bytes the port gave;
* ``read_failed(why, now)`` / ``write_failed(why, now)``: the port broke;
* ``deliver(motors, leds, now)``: the controller's outputs (None: did not fire);
* ``stop_motors(now)``: a fault in the controller, or the end of the run;
* ``begin_close()``: the run is ending (no more polls);
* ``handle_timer(now)``: the time ``timer()`` named has come.

and after each call does what it decided:

* ``take_output()``: the bytes to write to the port now (``write_failed`` if that fails;
  ``outbox`` is not empty when there are some);
* ``take_events()``: the input events (qualified name, value) to hand to the engine;
* ``take_warnings()``: what to tell the user;
* ``want_port``: False -> close the port (after writing the output); True while the
  port is closed -> open it (then ``opened`` or ``open_failed``);
* ``timer()``: when to call ``handle_timer`` next (None: no deadline).

The rules (docs/khepera.md): replies are matched to commands by their letter; at most
one request and one actuator command are in flight; a reply is lost after
``reply_timeout_ms``; ``z`` answers the oldest command in flight; when nothing valid comes
for ``silence_timeout_ms`` while the robot owes an answer, the link goes down: ``D,0,0``,
the port closed, reopened every ``retry_ms``, and ``D,0,0`` again first thing after.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields
from typing import Any, Iterable

from .. import robots
from ..robots import OutputError, RobotModel
from . import protocol as p


@dataclass
class LinkStats:
    """Counters of everything the link tolerated; ``errors`` is what ``link.errors`` shows."""

    sent: int = 0
    replies: int = 0
    banner: int = 0  # unparsable lines before the first reply (power-on text)
    blank: int = 0
    garbage: int = 0  # unparsable lines after a reply
    rejected: int = 0  # z,... replies
    lost: int = 0  # replies that never came
    overflow: int = 0  # lines longer than the splitter's bound
    partial: int = 0  # unfinished lines dropped by a reconnection
    unsolicited: int = 0  # readings nobody asked for (pushed by a simulator)
    unexpected: int = 0  # acknowledgements nobody waits for (late replies)
    silences: int = 0
    disconnects: int = 0
    reconnects: int = 0
    bad_outputs: int = 0  # motors/leds values that are not what robot-io.md says

    @property
    def errors(self) -> int:
        return (self.garbage + self.rejected + self.lost + self.overflow + self.partial
                + self.silences + self.disconnects)

    def as_dict(self) -> dict[str, int]:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["errors"] = self.errors
        return d


class LinkMachine:
    """One robot link's state, without I/O (see the module docstring for the protocol).

    Args:
        config: the link's settings: any object with ``poll_ms``, ``reply_timeout_ms``,
            ``silence_timeout_ms``, ``retry_ms``, ``eol``, ``max_speed`` and
            ``mm_per_pulse`` (a ``RobotConfig``).
        wanted: the inputs the plan reads, unqualified (``infrared``); only these are
            polled and emitted.
        prefix: put before every input name (``"r1."``; ``""`` for the default robot).
        speed: simulated seconds per real second of the clock ``now`` comes from (round
            trips are reported in real milliseconds).
        model: the robot type (default: the registry's default model).
        stats: the counters to keep (default: new ones).
    """

    def __init__(self, config: Any, wanted: Iterable[str], prefix: str = "", speed: float = 1.0,
                 model: RobotModel | None = None, stats: LinkStats | None = None) -> None:
        self.model = model = model or robots.get()
        self.stats = stats if stats is not None else LinkStats()
        self.splitter = p.LineSplitter()
        self._prefix, self._mm_per_pulse = prefix, config.mm_per_pulse
        self._link_fields = model.input("link").fields
        self._wire(wanted)
        self._speed = speed
        self._poll = config.poll_ms / 1000.0
        self._reply_timeout = config.reply_timeout_ms / 1000.0
        self._silence = config.silence_timeout_ms / 1000.0
        self._silence_ms = config.silence_timeout_ms
        self._retry = config.retry_ms / 1000.0
        self._limit = config.max_speed
        eol = p.EOL[config.eol]
        self._eol = eol
        self._lines = {c: p.request(c, eol) for c in p.SENSOR_COMMANDS}
        self._lines["G"] = p.set_position(0, 0, eol)
        self._set_speed = p.speed_format(eol)  # % (left, right): ints from RobotModel.motors
        self._stop = p.set_speed(0, 0, eol)
        # what the driver takes after each call
        self.events: list[tuple[str, Any]] = []
        self.warnings: list[str] = []
        #: the command lines to write; ``take_output()`` joins and empties it
        self.outbox: list[bytes] = []
        self._batch = 0  # lines in the last take_output(), uncounted if writing them fails
        #: False: the port must be closed; True while it is closed: open it
        self.want_port = True
        #: the port is open (between opened() and the link going down)
        self.up = False
        #: a valid reply came since the port opened (the ``link`` signal's ``connected``)
        self.connected = False
        self.closing = False
        #: a ``d`` came while closing: the robot has the stop
        self.stop_acked = False
        self._started = False
        self._retry_at: float | None = None
        self._now = 0.0  # the time of the latest call: when events not yet taken are due
        self._latency = 0.0
        self._posted_link: tuple | None = None
        self._attach(0.0)

    def _wire(self, wanted: Iterable[str]) -> None:
        """What to poll and which input each reply feeds, for the inputs ``wanted``."""
        model, local = self.model, set(wanted)
        self._post = {s: self._prefix + s for s in model.input_types if s in local}
        self._link_key = self._post.get("link")
        self._polls = [c for c, sigs in p.SENSOR_COMMANDS.items() if any(s in local for s in sigs)]
        # reply letter -> what it feeds: (qualified name, record keys or (), scale or None)
        self._readings = {
            letter: [(self._post[s], model.input(s).fields,
                      self._mm_per_pulse if model.input(s).scaled else None)
                     for s in sigs if s in self._post]
            for letter, sigs in p.SENSOR_COMMANDS.items()}

    def want(self, wanted: Iterable[str], now: float) -> None:
        """A swap of plans: from the next poll cycle on, read what the new plan reads.

        A request already in flight is answered and counted as before; a reading of an
        input no longer wanted is no longer emitted.
        """
        self._now = now
        pushed = self._push
        self._wire(wanted)
        self._push = self._poll == 0 and bool(self._polls)
        if self._push and not pushed:
            self._quiet_since = now  # silence counts from now: nothing was owed before
        if self.up:
            self._pump(now)

    # -- what happened --------------------------------------------------------------
    def opened(self, now: float) -> None:
        """The port is open: the first time (``G,0,0``, then polls) or again (``D,0,0``)."""
        self._now = now
        first = not self._started
        self._started = True
        self.up, self.want_port, self._retry_at = True, True, None
        self._attach(now)
        if self.closing:
            return  # reopened only to stop the robot: close() sends that
        if first:
            self._req_queue.append("G")  # reset the counters: wheels count from the run's start
        else:
            self.stats.reconnects += 1
            # the robot may still run on the command it had when the line went quiet
            self._emergency_stop(now)
        self._pump(now)
        self._link_update()

    def open_failed(self, now: float) -> None:
        """An attempt to reopen the port failed: the next one ``retry_ms`` from now."""
        self._now = now
        self.want_port = False
        self._retry_at = now + self._retry
        self._link_update()

    def receive(self, data: bytes, now: float) -> None:
        """Bytes from the port: lines, replies, readings; then the next commands."""
        self._now = now
        for line in self.splitter.feed(data):
            self._on_line(line, now)
        st = self.splitter.stats
        self.stats.blank, self.stats.overflow = st.blank, st.overflow
        if self.up:
            self._pump(now)
        if self._link_key is not None:
            self._link_update()

    def read_failed(self, why: str, now: float) -> None:
        """The port cannot be read (the other end closed, the device is gone): link down."""
        self._now = now
        if self.up:
            self.stats.disconnects += 1
            self._down(why, now)
        self._link_update()

    def write_failed(self, why: str, now: float) -> None:
        """The bytes of the last ``take_output()`` could not be written: link down."""
        self._now = now
        self.stats.sent -= self._batch
        self._batch = 0
        if self.up and not self.closing:
            self.stats.disconnects += 1
            self._down(why, now)
        self._link_update()

    def deliver(self, motors: Any, leds: Any, now: float) -> None:
        """The controller's ``motors`` and ``leds`` (None: that output did not fire).

        A command goes out only for a value that differs from the last one sent (each
        LED on its own); while a ``D`` is unanswered the newest value waits for it.
        """
        self._now = now
        if motors is not None:
            self._want_motors(motors)
        if leds is not None:
            self._want_leds(leds)
        if self._act_queue and self._act is None and self.up:
            self._pump(now)

    def stop_motors(self, now: float) -> None:
        """``D,0,0`` now (a fault, the end of the run); the next ``motors`` value drives again."""
        self._now = now
        self._emergency_stop(now)

    def begin_close(self) -> None:
        """The run is ending: no more requests; readings are no longer emitted."""
        self.closing = True
        self._req_queue.clear()

    def handle_timer(self, now: float) -> None:
        """The clock's work: lost replies, silence, the next poll, the time to reopen."""
        self._now = now
        if self.up:
            self._check_timeouts(now)
            if self._quiet_since is not None and now >= self._quiet_since + self._silence:
                self.stats.silences += 1
                why = f"no reply for {self._silence_ms:g} ms"
                if self._push:
                    why += " (with --poll 0 the robot must push its readings)"
                self._down(why, now)
            else:
                self._pump(now)
        elif self._retry_at is not None and now >= self._retry_at:
            self._retry_at = None
            self.want_port = True
        self._link_update()

    # -- what to do -----------------------------------------------------------------
    def timer(self) -> float | None:
        """When ``handle_timer`` must run next: a poll, a reply's timeout, the silence
        deadline, the time to reopen the port; now, when events wait to be taken."""
        if self.events:
            return self._now
        if not self.up:
            return self._retry_at  # None while an attempt to reopen is under way
        t = math.inf
        timeout = self._reply_timeout
        if self._req is not None:
            t = self._req[1] + timeout
        elif self._poll > 0 and self._polls and not self.closing:
            t = self._next_poll
        if self._act is not None:
            t = min(t, self._act[1] + timeout)
        if self._extra_d:
            t = min(t, self._extra_d[0] + timeout)
        if self._quiet_since is not None:
            t = min(t, self._quiet_since + self._silence)
        return None if t == math.inf else t

    def overdue(self, now: float) -> bool:
        """Whether a reply or a reading is late (a timeout or the silence is due): the
        driver should first give the machine what the port holds already."""
        if not self.up:
            return False
        timeout = self._reply_timeout
        if self._req is not None and now >= self._req[1] + timeout:
            return True
        if self._act is not None and now >= self._act[1] + timeout:
            return True
        if self._extra_d and now >= self._extra_d[0] + timeout:
            return True
        return self._quiet_since is not None and now >= self._quiet_since + self._silence

    def take_output(self) -> bytes:
        """The bytes to write now (b"" for none)."""
        out = self.outbox
        if not out:
            return b""
        self.outbox = []
        self._batch = len(out)
        return out[0] if len(out) == 1 else b"".join(out)

    def take_events(self) -> list[tuple[str, Any]]:
        """The input events since the last call, in order."""
        events, self.events = self.events, []
        return events

    def take_warnings(self) -> list[str]:
        warnings, self.warnings = self.warnings, []
        return warnings

    # -- the state of one connection ------------------------------------------------
    def _attach(self, now: float) -> None:
        """Start afresh on a newly opened port."""
        self.stats.partial += 1 if self.splitter.reset() else 0
        self._seen_reply = False
        # when the robot became overdue: the first unanswered command since its last
        # reply, or its last reading when it pushes them; None while nothing is owed
        self._push = self._poll == 0 and bool(self._polls)
        self._quiet_since: float | None = now if self._push else None
        self._req_queue: deque[str] = deque()
        self._req: tuple[str, float] | None = None  # the request in flight, since when
        self._act_queue: dict[Any, None] = {}  # "D", or an LED's number, in order
        self._act: tuple[str, float] | None = None  # the actuator command in flight
        self._extra_d: deque[float] = deque()  # stops sent while another D was in flight
        self._next_poll = now
        self._motors_sent: tuple[int, int] | None = None
        self._motors_want: tuple[int, int] | None = None
        self._leds_sent: list[bool | None] = [None] * self.model.leds
        self._leds_want: list[bool | None] = [None] * self.model.leds

    def _down(self, why: str, now: float) -> None:
        """Stop the motors while we still can, drop the port, reopen it in ``retry_ms``."""
        self._emergency_stop(now)
        self.up = self.want_port = self.connected = False
        self._retry_at = now + self._retry
        self.warnings.append(f"link down: {why}")

    def _send(self, line: bytes, now: float) -> bool:
        if not self.up:
            return False
        if self._quiet_since is None:
            self._quiet_since = now
        self.outbox.append(line)
        self.stats.sent += 1
        return True

    def _emergency_stop(self, now: float) -> None:
        self._act_queue.pop("D", None)
        self._motors_want = None
        if self._send(self._stop, now):
            self._motors_sent = (0, 0)
            if self._act is None:
                self._act = ("D", now)
            else:
                self._extra_d.append(now)

    def _want_motors(self, value: Any) -> None:
        try:
            want = self.model.motors(value, self._limit)
        except OutputError as exc:  # a fault like any other: the robot must not drive on
            self.stats.bad_outputs += 1
            self.warnings.append(f"stopped the motors: motors value {value!r}: {exc}")
            self._emergency_stop(self._now)
            return
        if want != self._motors_want:
            self._motors_want = want
            self._act_queue["D"] = None

    def _want_leds(self, value: Any) -> None:
        try:
            states = self.model.led_states(value)
        except OutputError as exc:
            self.stats.bad_outputs += 1
            self.warnings.append(f"ignored leds value {value!r}: {exc}")
            return
        for n, on in enumerate(states):
            if on != self._leds_want[n]:
                self._leds_want[n] = on
                self._act_queue[n] = None

    def _pump(self, now: float) -> None:
        """Send the next request and the next actuator command if their slots are free."""
        if self._act is None and self._act_queue and not self.closing:
            while self._act_queue:
                key = next(iter(self._act_queue))
                del self._act_queue[key]
                if key == "D":
                    if self._motors_want is None or self._motors_want == self._motors_sent:
                        continue
                    if self._send(self._set_speed % self._motors_want, now):
                        self._motors_sent = self._motors_want
                        self._act = ("D", now)
                    break
                if self._leds_want[key] == self._leds_sent[key]:
                    continue
                if self._send(p.set_led(key, int(self._leds_want[key]), self._eol), now):
                    self._leds_sent[key] = self._leds_want[key]
                    self._act = ("L", now)
                break
        if self._req is None:
            if not self._req_queue and self._poll > 0 and self._polls and now >= self._next_poll:
                if not self.closing:
                    self._req_queue.extend(self._polls)
                    self._next_poll = now + self._poll
            if self._req_queue:
                letter = self._req_queue.popleft()
                if self._send(self._lines[letter], now):
                    self._req = (letter, now)

    def _check_timeouts(self, now: float) -> None:
        # deadlines as timer() computes them, so a call at exactly timer() always acts
        timeout = self._reply_timeout
        if self._req is not None and now >= self._req[1] + timeout:
            self.stats.lost += 1
            self._req = None
        if self._act is not None and now >= self._act[1] + timeout:
            self.stats.lost += 1
            self._act = None
        while self._extra_d and now >= self._extra_d[0] + timeout:
            self.stats.lost += 1
            self._extra_d.popleft()

    def _on_line(self, line: str, now: float) -> None:
        reply = p.parse_line(line)
        if reply is None:
            if self._seen_reply:
                self.stats.garbage += 1
            else:
                self.stats.banner += 1
            return
        self._quiet_since = now if self._push else None
        self._seen_reply = True
        letter, values = reply
        if letter == "z":
            # z does not say what it answers; the robot answers in order, so the oldest
            self.stats.rejected += 1
            older = min((s for s in (self._req, self._act) if s), key=lambda s: s[1], default=None)
            if older is self._req:
                self._req = None
            elif older is not None:
                self._act = None
            return
        self.stats.replies += 1
        letter = letter.upper()
        sent: float | None = None
        if self._req is not None and self._req[0] == letter:
            sent, self._req = self._req[1], None
        elif self._act is not None and self._act[0] == letter:
            sent, self._act = self._act[1], None
        elif letter == "D" and self._extra_d:
            sent = self._extra_d.popleft()
        if letter == "D" and self.closing:
            self.stop_acked = True
        if sent is not None:
            rtt = (now - sent) * 1000.0 / self._speed
            self._latency = rtt if self._latency == 0.0 else 0.8 * self._latency + 0.2 * rtt
        elif letter in p.SENSOR_COMMANDS:
            self.stats.unsolicited += 1
        else:
            self.stats.unexpected += 1
        if letter in p.SENSOR_COMMANDS and not self.closing:
            self._post_reading(letter, values)
        self.connected = True

    def _post_reading(self, letter: str, values: list) -> None:
        """The input events of one reading: the list as it came, or a record of it."""
        for key, keys, scale in self._readings[letter]:
            if not keys:
                value: Any = values
            elif scale is None:
                value = dict(zip(keys, values))
            else:
                value = {k: v * scale for k, v in zip(keys, values)}
            self.events.append((key, value))

    def _link_update(self) -> None:
        """Emit ``link`` when connected or errors changed, or latency moved noticeably."""
        if self._link_key is None:
            return
        lat = round(self._latency, 2)
        now = (self.connected, lat, self.stats.errors)
        old = self._posted_link
        if old is None and now == (False, 0.0, 0):
            return  # nothing has happened yet: the first value is the first change
        if old is not None and old[0] == now[0] and old[2] == now[2]:
            if abs(lat - old[1]) <= max(0.5, 0.2 * old[1]):
                return
        self._posted_link = now
        self.events.append((self._link_key, dict(zip(self._link_fields, now))))
