"""Test doubles for the Khepera tests: a recording bus, a source run inside a real
engine, and hand-written Programs."""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Iterable

from scarab.runtime.clock import WallClock
from scarab.runtime.engine import Engine, RuntimeFault
from scarab.runtime.source import Source


class RecordingBus:
    """A ``Bus`` that keeps what a source posts and warns, on a wall clock."""

    def __init__(self) -> None:
        self.clock = WallClock()
        self.posts: list[tuple[float, str, Any]] = []
        self.warnings: list[str] = []
        self.stopped: str | None = None
        self.wakes = 0
        self._cond = threading.Condition()

    def post(self, name: str, value: Any) -> None:
        with self._cond:
            self.posts.append((self.clock.now(), name, value))
            self._cond.notify_all()

    def warn(self, source: str, message: str) -> None:
        with self._cond:
            self.warnings.append(f"{source}: {message}")
            self._cond.notify_all()

    def stop(self, reason: str) -> None:
        self.stopped = reason

    def wake(self) -> None:
        self.wakes += 1

    def values(self, name: str) -> list[Any]:
        with self._cond:
            return [v for _, n, v in self.posts if n == name]

    def wait_for(self, pred: Callable[["RecordingBus"], bool], timeout: float = 5.0) -> None:
        """Wait until ``pred(bus)`` holds (AssertionError on timeout)."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while not pred(self):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"bus: condition not met; posts {self.posts[-10:]}")
                self._cond.wait(left)


class _Remote:
    """The program of ``Driven``: records the inputs, turns test calls into outputs."""

    def __init__(self, driven: "Driven", wanted: Iterable[str]) -> None:
        self.driven = driven
        self.wanted = frozenset(wanted)
        self.inputs = {w: "Any" for w in self.wanted}
        self.inputs.update({"__outputs": "Any", "__fault": "Any", "__sync": "Any"})

    def start(self, now: float) -> list:
        return []

    def push(self, name: str, value: Any, now: float) -> list:
        if name == "__outputs":
            return list(value.items())  # the engine delivers them to the source
        if name == "__fault":
            self.driven.engine.fault(RuntimeFault(now, "test", "spec.yaml:3:5", value))
            return []
        if name == "__sync":
            value.set()
            return []
        self.driven.bus.post(name, value)
        return []

    def next_due(self) -> None:
        return None

    def fire_due(self, now: float) -> list:
        return []


class _Handle(Source):
    """Opened after the source under test: hands ``Driven`` the engine's bus."""

    name = "test-handle"

    def __init__(self, driven: "Driven") -> None:
        self.driven = driven

    def open(self, bus: Any, wanted: frozenset[str]) -> None:
        self.driven.engine_bus = bus
        self.driven._opened.set()


class Driven:
    """A source running inside a real ``Engine`` on a wall clock, on a thread of its own.

    The test thread uses it as it would the source: ``deliver``, ``fault`` and
    ``close`` go through the engine (outputs of a small program, a runtime fault,
    ``request_stop``), so the source is only ever called from the engine's thread, as
    in ``scarab run``; ``deliver`` and ``fault`` return once the source has had them.
    The inputs the engine took are in ``bus.posts``, its warnings in ``bus.warnings``,
    a stop the source asked for in ``bus.stopped``.  Other attributes are the source's.
    An exception that ended the engine's run is re-raised by ``close`` (and kept in
    ``error``).
    """

    def __init__(self, source: Any, wanted: Iterable[str], bus: RecordingBus | None = None) -> None:
        self.source = source
        self.bus = bus if bus is not None else RecordingBus()
        self.error: BaseException | None = None
        self.summary = None
        self.engine_bus: Any = None
        self._opened = threading.Event()
        self._close_reason: str | None = None
        self.engine = Engine(_Remote(self, wanted), [source, _Handle(self)], WallClock(),
                             on_warning=self.bus.warn)
        self.thread = threading.Thread(target=self._run, name="test-engine", daemon=True)
        self.thread.start()
        if not self._opened.wait(10):
            raise AssertionError("the engine did not open the source")
        if self.error is not None:
            raise self.error

    def _run(self) -> None:
        try:
            self.summary = self.engine.run(None)
            if self.summary.reason != self._close_reason:
                self.bus.stop(self.summary.reason)
        except BaseException as exc:  # noqa: BLE001 - handed to the test thread
            self.error = exc
        finally:
            self._opened.set()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.source, name)

    def _call(self, name: str, value: Any) -> None:
        done = threading.Event()
        self.engine_bus.post(name, value)
        self.engine_bus.post("__sync", done)
        if not done.wait(5) and self.thread.is_alive():
            raise AssertionError(f"the engine did not take {name}")

    def deliver(self, now: float, outputs: dict) -> None:
        self._call("__outputs", dict(outputs))

    def fault(self, now: float, message: str) -> None:
        self._call("__fault", message)

    def join(self, timeout: float = 10.0) -> None:
        """Wait for the run to end by itself (a source asked to stop, an exception)."""
        self.thread.join(timeout)
        if self.thread.is_alive():
            raise AssertionError("the engine is still running")

    def close(self, reason: str) -> None:
        if self._close_reason is None:
            self._close_reason = reason
            self.engine.request_stop(reason)
            self.join()
        if self.error is not None:
            raise self.error


class NoDescriptor:
    """A transport seen without its descriptor: the link falls back to a reader thread."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def read_some(self, wait: float) -> bytes:
        return self.inner.read_some(wait)

    def write(self, data: bytes) -> None:
        self.inner.write(data)

    def close(self) -> None:
        self.inner.close()


class WallAvoider:
    """Reads ``infrared``; turns left when the front sensors see something, else forward.

    Args:
        robot: the robot's name (None: the default robot).
        fail_after: raise RuntimeError on this reading (None: never), to test clean-up.
    """

    def __init__(self, robot: str | None = None, fail_after: int | None = None,
                 on_reading: Callable[[int], None] | None = None) -> None:
        self.prefix = f"{robot}." if robot else ""
        self.inputs = {self.prefix + "infrared": "List Int"}
        self.fail_after = fail_after
        self.on_reading = on_reading
        self.readings = 0

    def start(self, now: float) -> list:
        return []

    def push(self, name: str, value: Any, now: float) -> list:
        self.readings += 1
        if self.on_reading is not None:
            self.on_reading(self.readings)
        if self.fail_after is not None and self.readings >= self.fail_after:
            raise RuntimeError("controller bug")
        if max(value[2], value[3]) > 500:
            return [(self.prefix + "motors", {"left": -2, "right": 2})]
        return [(self.prefix + "motors", {"left": 2, "right": 2})]

    def next_due(self) -> None:
        return None

    def fire_due(self, now: float) -> list:
        return []


class Several:
    """Runs independent programs side by side (one per robot) as one Program."""

    def __init__(self, *programs: Any) -> None:
        self.programs = programs
        self.inputs = {k: v for p in programs for k, v in p.inputs.items()}

    def start(self, now: float) -> list:
        return [o for p in self.programs for o in p.start(now)]

    def push(self, name: str, value: Any, now: float) -> list:
        return [o for p in self.programs if name in p.inputs for o in p.push(name, value, now)]

    def next_due(self) -> None:
        return None

    def fire_due(self, now: float) -> list:
        return []


def wait_until(pred: Callable[[], bool], timeout: float = 5.0) -> None:
    """Poll ``pred`` until it holds (AssertionError on timeout)."""
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.005)
