"""Clocks: the only place the runtime learns what time it is.

The runtime and the simulator never read ``time.*`` themselves; they ask an injected
clock.  ``VirtualClock`` jumps straight to the next deadline (exact and as fast as the
CPU allows: tests, lockstep simulation, replay).  ``WallClock`` follows the machine's
monotonic clock, optionally scaled (``speed=2`` runs twice as fast as real time).
"""
from __future__ import annotations

import threading
import time as _time
from typing import Protocol


class Clock(Protocol):
    """What the engine and the sources may ask of time."""

    #: True when time only moves because the engine moves it.
    virtual: bool

    def now(self) -> float:
        """Seconds since the run started."""

    def wait_until(self, t: float, wake: threading.Event | None = None) -> None:
        """Block until ``now() >= t`` or until ``wake`` is set, whichever comes first."""

    def seconds_until(self, t: float) -> float:
        """Real seconds from now until clock time ``t`` (0 when it has passed)."""


class VirtualClock:
    """Exact simulated time: ``wait_until(t)`` returns at once with ``now() == t``."""

    virtual = True

    def __init__(self, start: float = 0.0) -> None:
        self._now = float(start)

    def now(self) -> float:
        return self._now

    def advance(self, t: float) -> None:
        """Move time forward to ``t`` (never backwards)."""
        if t > self._now:
            self._now = float(t)

    def wait_until(self, t: float, wake: threading.Event | None = None) -> None:
        if t > self._now:
            self._now = float(t)

    def seconds_until(self, t: float) -> float:
        return 0.0


class WallClock:
    """Real time from the monotonic clock, scaled by ``speed`` (1.0 = real time).

    ``spin``: the last ``spin`` real seconds of each wait are spent awake, looking at the
    clock, instead of asleep (``scarab run --realtime``: a sleeping processor of a virtual
    machine can take milliseconds to wake).  The engine's ``select`` does the same.
    """

    virtual = False

    def __init__(self, speed: float = 1.0, monotonic=_time.monotonic, spin: float = 0.0) -> None:
        if speed <= 0:
            raise ValueError("speed must be positive")
        if spin < 0:
            raise ValueError("spin must not be negative")
        self.speed = float(speed)
        self.spin = float(spin)
        self._monotonic = monotonic
        self._t0 = monotonic()

    def now(self) -> float:
        return (self._monotonic() - self._t0) * self.speed

    def seconds_until(self, t: float) -> float:
        return max((t - self.now()) / self.speed, 0.0)

    def wait_until(self, t: float, wake: threading.Event | None = None) -> None:
        while True:
            remaining = (t - self.now()) / self.speed
            if remaining <= 0:
                return
            if remaining <= self.spin:
                if wake is not None and wake.is_set():
                    return
                _time.sleep(0)  # awake, but letting other threads have the interpreter
                continue
            nap = min(remaining - self.spin, 0.05)
            if wake is None:
                _time.sleep(nap)
            elif wake.wait(nap):
                return
