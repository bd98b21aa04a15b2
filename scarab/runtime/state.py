"""State kept by the stateful signal forms between events (bounded memory)."""
from __future__ import annotations

from collections import deque
from typing import Any, Callable

MISSING = object()  # "nothing happened": distinct from every Scarab value, including Nothing


class DelayState:
    """The signal shifted back by ``by`` seconds: each event comes out ``by`` later."""

    __slots__ = ("by", "max", "queue", "dropped", "_sched", "_node")

    def __init__(self, by: float, max_events: int, sched: Callable[[int, float], None], node: int):
        self.by, self.max = by, max_events
        self.queue: deque = deque()
        self.dropped = 0
        self._sched, self._node = sched, node

    def push(self, now: float, value: Any) -> None:
        due = now + self.by
        self.queue.append((due, value))
        if len(self.queue) > self.max:
            self.queue.popleft()
            self.dropped += 1
        self._sched(self._node, due)

    def pop(self, now: float) -> Any:
        """The latest value due by ``now``, or MISSING (its event was dropped)."""
        out = MISSING
        q = self.queue
        while q and q[0][0] <= now:
            out = q.popleft()[1]
        return out


class HistoryState:
    """Every value the signal held during the last ``over`` seconds, oldest first."""

    __slots__ = ("over", "max", "entries", "_sched", "_node")

    def __init__(self, over: float, max_values: int, sched: Callable[[int, float], None], node: int, first: Any):
        self.over, self.max = over, max_values
        self.entries: deque = deque([(0.0, first)])
        self._sched, self._node = sched, node

    def values(self) -> list:
        return [v for _, v in self.entries]

    def push(self, now: float, value: Any) -> list:
        self.entries.append((now, value))
        # the value held until now leaves the window `over` seconds from now
        self._sched(self._node, now + self.over)
        while len(self.entries) > self.max:
            self.entries.popleft()
        return self.values()

    def expire(self, now: float) -> Any:
        """The shortened list if values left the window by ``now``, else MISSING."""
        e = self.entries
        changed = False
        while len(e) > 1 and e[1][0] + self.over <= now:
            e.popleft()
            changed = True
        return self.values() if changed else MISSING


class SyncState:
    """Pairs the n-th event of one signal with the n-th of the other (report 2.4)."""

    __slots__ = ("max", "left", "right", "dropped")

    def __init__(self, max_events: int):
        self.max = max_events
        self.left: deque = deque()
        self.right: deque = deque()
        self.dropped = 0

    def step(self, fired_a: bool, a: Any, fired_b: bool, b: Any) -> Any:
        left, right = self.left, self.right
        if left and right:  # the pair at the heads was emitted by the previous event
            left.popleft()
            right.popleft()
        if fired_a:
            left.append(a)
        if fired_b:
            right.append(b)
        for q in (left, right):
            if len(q) > self.max:
                q.popleft()
                self.dropped += 1
        if left and right:
            return (left[0], right[0])
        return MISSING
