"""The engine: one input event at a time, in time order, on an injected clock.

The order of one step is written down here and nowhere else:

1. pick the earliest due event: a source's scheduled event (sources in their list
   order), then the program's own timers (``every``, ``delay``, ``history``);
   events from the outside world (a robot's port read when readable, events
   posted by a source's thread) are stamped when taken, never before the last event;
2. advance the clock to its time;
3. record it (when recording) and push it through the program, which updates only
   the nodes the input can reach, in plan order, and returns the outputs that fired;
   an async signal's request made in it goes to the executor (``executor.py``, a
   source), whose result comes back later as an input event of the signal (step 1);
4. hand those outputs to every sink (printer, recorder, dashboard) and every source
   (robots send their motor commands).

Between two events, a swap of plans asked for with ``swap(plan)`` (any thread) is
taken at time t = max(the last event's time, the clock): the program's own timer
events due at or before t run first; then the new program takes over the old one's
state (``Program.take_over``), it is recorded, the outputs of its swap tick are handed
on as in step 4, and the ``on_swap`` listeners get its report.  Sources stay open.
A replay takes a recorded swap at the same place: after the events recorded before
it and the timers due at or before its time.

The run ends at ``duration``, when a source asks to stop, or when no event can come:
nothing is scheduled and every realtime source is ``idle`` (an executor with every
request answered is; a robot link never is).

Whatever ends the run - the end of ``duration``, Ctrl-C, SIGTERM, an exception, a
source asking to stop - every source's ``close`` is called exactly once, so robots
always receive their stop command.
"""
from __future__ import annotations

import os
import select
import sys
import threading
import time
from collections import deque
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Iterator, Mapping, Protocol, Sequence

from .clock import Clock, VirtualClock
from .source import Source
from .swap import SwapReport

Output = tuple[str, Any]
Sink = Callable[[float, str, Any], None]
#: late scheduled events the realtime loop runs before it looks at its descriptors anyway
POLL_EVERY = 64


_courtesy = threading.Lock()
_courteous = [0, 0.0]  # how many threads are in ``responsive``, and the interval before the first


@contextmanager
def responsive(interval: float = 0.0005) -> Iterator[None]:
    """While inside, switch threads every ``interval`` seconds (Python's default: 5 ms).

    For a thread that works beside the engine's (compiling a spec, preparing a program):
    the two share the interpreter lock, and the engine's thread then waits at most
    ``interval`` for it, not 5 ms at a time (bench/README.md, "Hot reload").
    """
    with _courtesy:
        if _courteous[0] == 0:
            _courteous[1] = sys.getswitchinterval()
            sys.setswitchinterval(min(interval, _courteous[1]))
        _courteous[0] += 1
    try:
        yield
    finally:
        with _courtesy:
            _courteous[0] -= 1
            if _courteous[0] == 0:
                sys.setswitchinterval(_courteous[1])


class Program(Protocol):
    """An instantiated plan: state plus the generated update functions.

    Two optional members make the engine faster and are used when present (``Program``
    in program.py has both): ``handler(name)``, the function ``(value, now) -> outputs``
    that ``push(name, ...)`` calls, and ``has_timers``, False when ``next_due`` is
    always None.  Two more make ``Engine.swap`` possible: ``successor(plan)``, a new
    program prepared to take over from this one (any thread), and
    ``take_over(old, now) -> outputs`` (the engine's thread), with ``swap`` the diff
    and ``plan`` the plan.
    """

    #: qualified input name -> Scarab type (as text)
    inputs: Mapping[str, str]

    def start(self, now: float) -> Sequence[Output]:
        """Run the start tick (constants fire) and return the outputs that fired."""

    def push(self, name: str, value: Any, now: float) -> Sequence[Output]:
        """Run one input event and return the outputs that fired, in plan order."""

    def next_due(self) -> float | None:
        """When the program's own next timer event is due (None: no timers)."""

    def fire_due(self, now: float) -> Sequence[Output]:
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
    """How a run ended (``reason``, ``t_end``), and what it did."""

    reason: str
    t_end: float
    events: int = 0
    outputs: int = 0
    faults: list[RuntimeFault] = field(default_factory=list)
    swaps: int = 0


class Recorder(Protocol):
    """Gets every input event (and, when it has ``swap(t, plan)``, every swap) for replay."""

    def event(self, t: float, name: str, value: Any) -> None: ...


class _SwapRequest:
    """A prepared swap on its way to the engine's thread."""

    def __init__(self, plan: dict, base: Any, new: Any, wait: bool) -> None:
        self.plan, self.base, self.new, self.wait = plan, base, new, wait
        self.done = threading.Event()
        self.report: SwapReport | None = None
        self.stale = False  # another swap got in first: prepare again
        self.error: BaseException | None = None


class _Bus:
    def __init__(self, engine: "Engine") -> None:
        self.clock = engine.clock
        self._engine = engine

    def post(self, name: str, value: Any) -> None:
        self._engine._posted.append((name, value))  # deque.append is atomic
        self._engine._wake()

    def warn(self, source: str, message: str) -> None:
        self._engine.on_warning(source, message)

    def stop(self, reason: str) -> None:
        self._engine.request_stop(reason)

    def wake(self) -> None:
        self._engine._changed = True
        self._engine._wake()

    def swap(self, plan: dict) -> None:
        self._engine.swap(plan, wait=False)


def _handlers(program: Program) -> dict[str, Callable[[Any, float], Sequence[Output]]]:
    """Input name -> the function running one event of it (``Program.handler`` when offered)."""
    handler = getattr(program, "handler", None)
    if handler is not None:
        return {name: handler(name) for name in program.inputs}
    return {name: (lambda value, t, name=name: program.push(name, value, t)) for name in program.inputs}


class Engine:
    """Runs a program against sources on a clock.

    Args:
        program: the instantiated plan.
        sources: input sources, in tie-break order.
        clock: a ``VirtualClock`` (exact, fast) or a ``WallClock``.
        sinks: called as ``sink(t, output_name, value)`` for every output that fires.
        recorder: gets every input event with its time, for replay (and every swap).
        on_warning: called as ``on_warning(source, message)``.
        on_swap: called on the engine's thread with the ``SwapReport`` of every swap.
    """

    def __init__(
        self,
        program: Program,
        sources: Sequence[Source] = (),
        clock: Clock | None = None,
        sinks: Iterable[Sink] = (),
        recorder: Recorder | None = None,
        on_warning: Callable[[str, str], None] | None = None,
        on_swap: Iterable[Callable[[SwapReport], None]] = (),
    ) -> None:
        self.program = program
        self.sources = list(sources)
        self.clock = clock if clock is not None else VirtualClock()
        self.sinks = list(sinks)
        self.recorder = recorder
        self.on_warning = on_warning or (lambda source, message: None)
        self.on_swap = list(on_swap)
        self._swaps: deque[_SwapRequest] = deque()
        self._swap_lock = threading.Lock()  # taken to queue a swap, and when the run ends
        self._thread: int | None = None  # the engine's thread while it runs
        self._ended = False
        self._wakeup = threading.Event()  # wakes a wall-clock wait of the scheduled loop
        self._wanted: list[frozenset[str]] = []
        self._posted: deque[tuple[str, Any]] = deque()
        self._pipe: tuple[int, int] | None = None  # wakes the select() of a realtime run
        self._sleeping = False
        self._changed = False
        self._stop_reason: str | None = None
        self._last_t = 0.0
        self._due: list[float | None] = []
        self._receivers: list[Source] = []
        self._handlers: dict[str, Callable[[Any, float], Sequence[Output]]] = {}
        self._timers = True  # False when the program says it has no timers (has_timers)
        self.summary = RunSummary(reason="", t_end=0.0)
        realtime = [s.name for s in self.sources if s.realtime]
        if realtime and self.clock.virtual:
            raise ValueError(
                f"source {realtime[0]} talks to the real world and needs a wall clock; "
                "run without a virtual clock"
            )

    # -- control -----------------------------------------------------------------
    def request_stop(self, reason: str) -> None:
        """Thread-safe (and safe in a signal handler): end the run after the current event."""
        if self._stop_reason is None:
            self._stop_reason = reason
        self._wake()

    def _wake(self) -> None:
        """Interrupt the engine's select() or its wait for the clock, if it is in one (any thread)."""
        self._wakeup.set()
        if self._sleeping and self._pipe is not None:
            try:
                os.write(self._pipe[1], b"\0")
            except OSError:  # the pipe is full: the engine is being woken already
                pass

    def fault(self, fault: RuntimeFault) -> None:
        """Called by the program when an expression fails: make every robot safe."""
        self.summary.faults.append(fault)
        for s in self.sources:
            s.fault(fault.t, f"{fault.location}: {fault.message}")
        self._changed = True

    # -- swapping plans ------------------------------------------------------------
    def swap(self, plan: dict, wait: bool = True) -> SwapReport | None:
        """Run ``plan`` in place of the running program, between two events, keeping what is unchanged.

        Any thread.  The new program is prepared in the calling thread (its code is
        generated and compiled there), then taken by the engine's thread before its
        next event: docs/reload.md says what is kept, started and recomputed.  With
        ``wait`` (not from the engine's own thread, a source or a sink), it returns the
        report once the swap is done; otherwise None at once, and the ``on_swap``
        listeners get the report.  Before the run starts, the swap is taken right after
        the start tick.  Returns None, too, when the run ended first.

        Raises:
            PlanError: the plan cannot run (the running program goes on, untouched).
        """
        own = self._thread == threading.get_ident()
        if own and wait:
            raise RuntimeError("swap(wait=True) from the engine's own thread would wait for itself")
        while True:
            base = self.program
            if own:
                new = base.successor(plan)
            else:
                with responsive():
                    new = base.successor(plan)
            req = _SwapRequest(plan, base, new, wait)
            with self._swap_lock:
                if self._ended:
                    return None
                self._swaps.append(req)
            self._changed = True
            self._wake()
            if not wait:
                return None
            req.done.wait()
            if req.error is not None:
                raise req.error
            if not req.stale:
                return req.report

    def _take_swap(self) -> None:
        """Take the next swap asked for (the engine's thread, between two events)."""
        with self._swap_lock:
            req = self._swaps.popleft()
        try:
            if req.base is not self.program:  # another swap got in since it was prepared
                if req.wait:
                    req.stale = True  # its caller prepares it again, in its own thread
                    return
                try:
                    req.new = self.program.successor(req.plan)
                except Exception as exc:
                    self.on_warning("swap", f"the swap failed, the running plan goes on: {exc}")
                    req.error = exc
                    return
            t = max(self._last_t, self.clock.now())
            if self._timers:
                due = self.program.next_due()
                while due is not None and due <= t:
                    self._run_scheduled(due, -1)
                    due = self.program.next_due()
            self._last_t = t
            began = time.perf_counter()  # how long the swap takes, for its report: never a time of the run
            old, new = self.program, req.new
            try:
                outputs = new.take_over(old, t)
            except Exception as exc:  # old is untouched: it goes on
                self.on_warning("swap", f"the swap failed, the running plan goes on: {exc.__class__.__name__}: {exc}")
                req.error = exc
                return
            self.program = new
            self._handlers = _handlers(new)
            self._timers = getattr(new, "has_timers", True)
            notes = self._want(new)
            record = getattr(self.recorder, "swap", None)
            if record is not None:
                record(t, new.plan)
            self._dispatch(t, outputs)
            self._changed = True
            self.summary.swaps += 1
            req.report = SwapReport.of(new.swap, new.plan, t, time.perf_counter() - began,
                                       [name for name, _ in outputs], notes)
            for listener in self.on_swap:
                listener(req.report)
        finally:
            req.done.set()

    def _want(self, program: Program) -> list[str]:
        """Tell each source what the new program reads of it; what a source cannot read is a note."""
        notes = []
        inputs = set(program.inputs)
        for i, s in enumerate(self.sources):
            wanted = frozenset(inputs.intersection(s.provides()))
            if wanted == self._wanted[i]:
                continue
            if s.want(wanted):
                self._wanted[i] = wanted
            elif wanted - self._wanted[i]:
                notes.append(f"{s.name} cannot start reading {', '.join(sorted(wanted - self._wanted[i]))} "
                             "while it runs: restart the run to read them")
        return notes

    # -- the loop ----------------------------------------------------------------
    def run(self, duration: float | None = None) -> RunSummary:
        """Run until ``duration`` seconds, until no event can come, or until stopped."""
        opened: list[Source] = []
        reason = "error"
        realtime = any(s.realtime for s in self.sources)
        try:
            with self._swap_lock:
                self._thread = threading.get_ident()  # swaps asked for from now on wait for the loop
            if realtime:
                self._pipe = os.pipe()
                for fd in self._pipe:
                    os.set_blocking(fd, False)
            bus = _Bus(self)
            wanted_all = set(self.program.inputs)
            self._wanted = []
            for s in self.sources:
                wanted = frozenset(wanted_all.intersection(s.provides()))
                self._wanted.append(wanted)
                s.open(bus, wanted)
                opened.append(s)
            # only sources that override deliver() are handed the outputs
            self._receivers = [s for s in self.sources
                               if getattr(type(s), "deliver", None) is not Source.deliver]
            self._due = [s.next_due() for s in self.sources]
            self._handlers = _handlers(self.program)
            self._timers = getattr(self.program, "has_timers", True)
            self._dispatch(0.0, self.program.start(0.0))
            reason = self._loop_realtime(duration) if realtime else self._loop_scheduled(duration)
        except KeyboardInterrupt:
            reason = "interrupted"
            raise
        except BaseException as exc:  # SystemExit from SIGTERM, errors: still stop motors
            reason = f"error: {exc.__class__.__name__}: {exc}"
            raise
        finally:
            with self._swap_lock:  # a swap asked for from now on is refused; those queued are dropped
                self._thread, self._ended = None, True
                dropped, self._swaps = list(self._swaps), deque()
            for req in dropped:
                req.done.set()
            self.summary.reason = reason
            self.summary.t_end = self._last_t
            for s in reversed(opened):
                try:
                    s.close(reason)
                except Exception as exc:  # one failing close must not skip the others
                    self.on_warning(s.name, f"close failed: {exc}")
            if self._pipe is not None:
                for fd in self._pipe:
                    os.close(fd)
                self._pipe = None
        return self.summary

    def _next_scheduled(self) -> tuple[float, int] | None:
        """Earliest (time, index) over sources (index >= 0) and program timers (-1)."""
        if self._changed:
            self._changed = False
            self._due[:] = [s.next_due() for s in self.sources]
        best: tuple[float, int] | None = None
        i = 0
        for t in self._due:
            if t is not None and (best is None or t < best[0]):
                best = (t, i)
            i += 1
        if self._timers:
            t = self.program.next_due()
            if t is not None and (best is None or t < best[0]):
                best = (t, -1)
        return best

    def _loop_scheduled(self, duration: float | None) -> str:
        """The loop without realtime sources: the hot path of simulations and tests.

        The same steps as ``_next_scheduled`` / ``_run_scheduled`` / ``_input``, written
        out in one function over local names, since it runs once per event.
        """
        sources, due, program, summary = self.sources, self._due, self.program, self.summary
        handlers, recorder, dispatch = self._handlers, self.recorder, self._dispatch
        wait, program_due = self.clock.wait_until, program.next_due
        wakeup = None if self.clock.virtual else self._wakeup  # a swap must not wait for the next event
        timers = self._timers
        last = self._last_t
        events_run = 0
        try:
            while self._stop_reason is None:
                if self._changed:
                    self._changed = False
                    if self._swaps:
                        self._take_swap()
                        program, handlers, timers = self.program, self._handlers, self._timers
                        program_due, last = program.next_due, self._last_t
                    due[:] = [s.next_due() for s in sources]
                best, idx, i = None, -1, 0
                for t in due:
                    if t is not None and (best is None or t < best):
                        best, idx = t, i
                    i += 1
                if timers:
                    t = program_due()
                    if t is not None and (best is None or t < best):
                        best, idx = t, -1
                if best is None:
                    return "no more events"
                if duration is not None and best > duration:
                    wait(duration)
                    self._last_t = max(last, duration)
                    return "duration"
                t = best if best > last else last
                if wakeup is None:
                    wait(t)
                else:
                    wakeup.clear()
                    if not self._changed:
                        wait(t, wakeup)
                    if self._changed:  # woken early (a swap, a source's thread): look again
                        continue
                self._last_t = last = t
                if idx < 0:
                    outputs = program.fire_due(t)
                    if outputs:
                        dispatch(t, outputs)
                    continue
                src = sources[idx]
                events = src.fire(t)
                due[idx] = src.next_due()
                for name, value in events:
                    events_run += 1
                    handler = handlers.get(name)
                    if handler is not None:
                        if recorder is not None:  # what the program takes: a log has no other inputs
                            recorder.event(t, name, value)
                        outputs = handler(value, t)
                        if outputs:
                            dispatch(t, outputs)
            return self._stop_reason
        finally:
            summary.events += events_run

    def _loop_realtime(self, duration: float | None) -> str:
        clock = self.clock
        behind = 0  # scheduled events run in a row, late
        while self._stop_reason is None:
            if self._swaps:
                self._take_swap()
            nxt = self._next_scheduled()
            if nxt is None and not self._posted and all(s.idle() for s in self.sources if s.realtime):
                return "no more events"
            now = clock.now()
            if nxt is not None and nxt[0] <= now and (duration is None or nxt[0] <= duration):
                self._run_scheduled(*nxt)
                behind += 1
                if behind >= POLL_EVERY:  # behind the clock: still look at the outside world
                    behind = 0
                    self._take_io(None, poll=True)
                continue
            behind = 0
            if duration is not None and now >= duration:
                self._last_t = max(self._last_t, duration)
                return "duration"
            deadline = nxt[0] if nxt else None
            if duration is not None and (deadline is None or deadline > duration):
                deadline = duration
            self._take_io(deadline)
        return self._stop_reason

    def _take_io(self, deadline: float | None, poll: bool = False) -> None:
        """Run posted events and readable sources; return at ``deadline`` or when events ran.

        One ``select`` covers every source's descriptors and the engine's wake-up pipe
        (written by ``bus.post`` and ``bus.wake`` from other threads and by
        ``request_stop``).  It also returns when a source's next scheduled event moved
        before ``deadline``, so the loop can look again.  ``poll``: look once, without
        waiting (the loop does so every ``POLL_EVERY`` late events, so a busy run still
        reads its robots and hears a stop).
        """
        clock, posted, sources = self.clock, self._posted, self.sources
        wake, spin = self._pipe[0], getattr(clock, "spin", 0.0)
        while True:
            if posted:
                name, value = posted.popleft()
                self._run_input(name, value, deadline)
                return
            if self._stop_reason is not None or ((self._changed or self._swaps) and not poll):
                return
            timeout = 0.0 if poll else 1.0 if deadline is None else min(clock.seconds_until(deadline), 1.0)
            if deadline is not None and timeout <= 0.0:
                return
            if deadline is not None and spin:  # the wait's last part awake (WallClock.spin)
                timeout = timeout - spin if timeout > spin else 0.0
            owners = {fd: i for i, s in enumerate(sources) for fd in s.waitables()}
            self._sleeping = True
            try:
                # what came before _sleeping was set wrote no wake-up: look once more
                if posted or self._stop_reason is not None or self._changed or self._swaps:
                    continue
                ready, _, _ = select.select([wake, *owners], [], [], timeout)
            finally:
                self._sleeping = False
            ran = sooner = False
            for fd in ready:
                if fd == wake:
                    try:
                        os.read(wake, 4096)
                    except BlockingIOError:
                        pass
                    continue
                i = owners[fd]
                now = clock.now()
                events = sources[i].ready(fd, now)
                due = self._due[i] = sources[i].next_due()
                if due is not None and (deadline is None or due < deadline):
                    sooner = True  # the source wants the clock sooner: let the loop look
                for name, value in events:
                    self._run_input(name, value, deadline, now)
                    ran = True
            if ran or sooner or poll:
                return

    def _run_input(self, name: str, value: Any, deadline: float | None, now: float | None = None) -> None:
        """Stamp an event from the outside world with the clock's time (``now``) and run it."""
        t = max(self.clock.now() if now is None else now, self._last_t)
        if deadline is not None and t > deadline:
            t = max(deadline, self._last_t)
        # scheduled events due before this one run first, so order = time order; at the same
        # time a source's event goes first, the program's timer after: the order of a replay,
        # which takes this event from the log as a source's
        nxt = self._next_scheduled()
        while nxt is not None and (nxt[0] < t or nxt[0] == t and nxt[1] >= 0):
            self._run_scheduled(*nxt)
            nxt = self._next_scheduled()
        self._last_t = t
        self._input(t, name, value)

    def _run_scheduled(self, t: float, idx: int) -> None:
        t = max(t, self._last_t)
        self._last_t = t
        if idx >= 0:
            src = self.sources[idx]
            events = src.fire(t)
            self._due[idx] = src.next_due()
            for name, value in events:
                self._input(t, name, value)
        else:
            self._dispatch(t, self.program.fire_due(t))

    def _input(self, t: float, name: str, value: Any) -> None:
        self.summary.events += 1
        handler = self._handlers.get(name)
        if handler is not None:
            if self.recorder is not None:  # what the program takes: a log has no other inputs
                self.recorder.event(t, name, value)
            self._dispatch(t, handler(value, t))

    def _dispatch(self, t: float, outputs: Sequence[Output]) -> None:
        if not outputs:
            return
        self.summary.outputs += len(outputs)
        for sink in self.sinks:
            for name, value in outputs:
                sink(t, name, value)
        if self._receivers:
            fired = dict(outputs)
            for s in self._receivers:
                s.deliver(t, fired)
            self._changed = True
