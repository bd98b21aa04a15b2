"""Test doubles for the Khepera tests: a recording bus and hand-written Programs."""
from __future__ import annotations

import threading
import time
from typing import Any, Callable

from scarab.runtime.clock import WallClock


class RecordingBus:
    """A ``Bus`` that keeps what a source posts and warns, on a wall clock."""

    def __init__(self) -> None:
        self.clock = WallClock()
        self.posts: list[tuple[float, str, Any]] = []
        self.warnings: list[str] = []
        self.stopped: str | None = None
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
