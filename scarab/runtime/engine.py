"""The engine: one input event at a time, in time order, on an injected clock.

The order of one step is written down here and nowhere else:

1. pick the earliest due event: a source's scheduled event (sources in their list
   order), then the program's own timers (``every``, ``delay``, ``history``);
   posted events (robot links) are stamped when taken, never before the last event;
2. advance the clock to its time;
3. record it (when recording) and push it through the program, which updates only
   the nodes the input can reach, in plan order, and returns the outputs that fired;
4. hand those outputs to every sink (printer, recorder, dashboard) and every source
   (robots send their motor commands).

Whatever ends the run - the end of ``duration``, Ctrl-C, SIGTERM, an exception, a
source asking to stop - every source's ``close`` is called exactly once, so robots
always receive their stop command.
"""
from __future__ import annotations

import queue
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Protocol, Sequence

from .clock import Clock, VirtualClock
from .source import Source

Output = tuple[str, Any]
Sink = Callable[[float, str, Any], None]


class Program(Protocol):
    """An instantiated plan: state plus the generated update functions."""

    #: qualified input name -> Scarab type (as text)
    inputs: Mapping[str, str]

    def start(self, now: float) -> list[Output]:
        """Run the start tick (constants fire) and return the outputs that fired."""

    def push(self, name: str, value: Any, now: float) -> list[Output]:
        """Run one input event and return the outputs that fired, in plan order."""

    def next_due(self) -> float | None:
        """When the program's own next timer event is due (None: no timers)."""

    def fire_due(self, now: float) -> list[Output]:
        """Run the program's timer events due at ``now``."""


@dataclass
class RuntimeFault:
    """A runtime error inside an expression, reported with its spec location."""

    t: float
    node: str
    location: str
    message: str


@dataclass
class RunSummary:
    reason: str
    t_end: float
    events: int = 0
    outputs: int = 0
    faults: list[RuntimeFault] = field(default_factory=list)


class Recorder(Protocol):
    def event(self, t: float, name: str, value: Any) -> None: ...


class _Bus:
    def __init__(self, engine: "Engine") -> None:
        self.clock = engine.clock
        self._engine = engine

    def post(self, name: str, value: Any) -> None:
        self._engine._posted.put((name, value))
        self._engine._wake.set()

    def warn(self, source: str, message: str) -> None:
        self._engine.on_warning(source, message)

    def stop(self, reason: str) -> None:
        self._engine.request_stop(reason)


class Engine:
    """Runs a program against sources on a clock.

    Args:
        program: the instantiated plan.
        sources: input sources, in tie-break order.
        clock: a ``VirtualClock`` (exact, fast) or a ``WallClock``.
        sinks: called as ``sink(t, output_name, value)`` for every output that fires.
        recorder: gets every input event with its time, for replay.
        on_warning: called as ``on_warning(source, message)``.
    """

    def __init__(
        self,
        program: Program,
        sources: Sequence[Source] = (),
        clock: Clock | None = None,
        sinks: Iterable[Sink] = (),
        recorder: Recorder | None = None,
        on_warning: Callable[[str, str], None] | None = None,
    ) -> None:
        self.program = program
        self.sources = list(sources)
        self.clock = clock if clock is not None else VirtualClock()
        self.sinks = list(sinks)
        self.recorder = recorder
        self.on_warning = on_warning or (lambda source, message: None)
        self._posted: queue.SimpleQueue = queue.SimpleQueue()
        self._wake = threading.Event()
        self._stop_reason: str | None = None
        self._last_t = 0.0
        self.summary = RunSummary(reason="", t_end=0.0)
        realtime = [s.name for s in self.sources if s.realtime]
        if realtime and self.clock.virtual:
            raise ValueError(
                f"source {realtime[0]} talks to the real world and needs a wall clock; "
                "run without a virtual clock"
            )

    # -- control -----------------------------------------------------------------
    def request_stop(self, reason: str) -> None:
        """Thread-safe: end the run after the current event."""
        if self._stop_reason is None:
            self._stop_reason = reason
        self._wake.set()

    def fault(self, fault: RuntimeFault) -> None:
        """Called by the program when an expression fails: make every robot safe."""
        self.summary.faults.append(fault)
        for s in self.sources:
            s.fault(fault.t, f"{fault.location}: {fault.message}")

    # -- the loop ----------------------------------------------------------------
    def run(self, duration: float | None = None) -> RunSummary:
        """Run until ``duration`` seconds, until no event can come, or until stopped."""
        opened: list[Source] = []
        reason = "error"
        try:
            bus = _Bus(self)
            wanted_all = set(self.program.inputs)
            for s in self.sources:
                wanted = frozenset(wanted_all.intersection(s.provides()))
                s.open(bus, wanted)
                opened.append(s)
            self._dispatch(0.0, self.program.start(0.0))
            reason = self._loop(duration)
        except KeyboardInterrupt:
            reason = "interrupted"
            raise
        except BaseException as exc:  # SystemExit from SIGTERM, errors: still stop motors
            reason = f"error: {exc.__class__.__name__}: {exc}"
            raise
        finally:
            self.summary.reason = reason
            self.summary.t_end = self._last_t
            for s in reversed(opened):
                try:
                    s.close(reason)
                except Exception as exc:  # one failing close must not skip the others
                    self.on_warning(s.name, f"close failed: {exc}")
        return self.summary

    def _next_scheduled(self) -> tuple[float, int] | None:
        """Earliest (time, index) over sources (index >= 0) and program timers (-1)."""
        best: tuple[float, int] | None = None
        for i, s in enumerate(self.sources):
            t = s.next_due()
            if t is not None and (best is None or t < best[0]):
                best = (t, i)
        t = self.program.next_due()
        if t is not None and (best is None or t < best[0]):
            best = (t, -1)
        return best

    def _loop(self, duration: float | None) -> str:
        realtime = any(s.realtime for s in self.sources)
        while True:
            if self._stop_reason is not None:
                return self._stop_reason
            nxt = self._next_scheduled()
            if realtime:
                deadline = nxt[0] if nxt else None
                if duration is not None and (deadline is None or deadline > duration):
                    deadline = duration
                if self._take_posted(deadline):
                    continue
                if self._stop_reason is not None:
                    return self._stop_reason
                if nxt is None or (duration is not None and nxt[0] > duration):
                    if duration is not None and self.clock.now() >= duration:
                        self._last_t = max(self._last_t, duration)
                        return "duration"
                    continue
            elif nxt is None:
                return "no more events"
            elif duration is not None and nxt[0] > duration:
                self.clock.wait_until(duration)
                self._last_t = max(self._last_t, duration)
                return "duration"
            t, idx = nxt
            self.clock.wait_until(max(t, self._last_t))
            self._run_scheduled(t, idx)

    def _take_posted(self, deadline: float | None) -> bool:
        """Wait for a posted event until ``deadline``; run it and return True if one came."""
        while True:
            try:
                name, value = self._posted.get_nowait()
            except queue.Empty:
                pass
            else:
                t = max(self.clock.now(), self._last_t)
                if deadline is not None and t > deadline:
                    t = max(deadline, self._last_t)
                # scheduled events due before this one run first, so order = time order
                nxt = self._next_scheduled()
                while nxt is not None and nxt[0] <= t:
                    self._run_scheduled(*nxt)
                    nxt = self._next_scheduled()
                self._last_t = t
                self._input(t, name, value)
                return True
            if self._stop_reason is not None:
                return False
            if deadline is not None and self.clock.now() >= deadline:
                return False
            self._wake.clear()
            if not self._posted.empty():
                continue
            if deadline is None:
                self._wake.wait(0.05)
            else:
                self.clock.wait_until(deadline, self._wake)

    def _run_scheduled(self, t: float, idx: int) -> None:
        t = max(t, self._last_t)
        self._last_t = t
        if idx >= 0:
            for name, value in self.sources[idx].fire(t):
                self._input(t, name, value)
        else:
            self._dispatch(t, self.program.fire_due(t))

    def _input(self, t: float, name: str, value: Any) -> None:
        self.summary.events += 1
        if self.recorder is not None:
            self.recorder.event(t, name, value)
        if name in self.program.inputs:
            self._dispatch(t, self.program.push(name, value, t))

    def _dispatch(self, t: float, outputs: list[Output]) -> None:
        if not outputs:
            return
        self.summary.outputs += len(outputs)
        for sink in self.sinks:
            for name, value in outputs:
                sink(t, name, value)
        fired = dict(outputs)
        for s in self.sources:
            s.deliver(t, fired)
