"""Map files (report 3.7): read before a run starts, saved while it runs, never half-written.

The text is the report's ``x,y;x,y;...`` (``scarab.lib.points``).  ``read_map`` gives a
file's points for the robot constant ``saved_map``; a bad entry is a ``MapFileError``
located at ``file:line:col``, raised before any robot moves.  ``write_map`` writes a
temporary file in the same directory, syncs it to disk, then renames it over the map:
whenever a run is killed, the file holds either the old map or the new one, whole.

``MapSaver`` is the source that keeps a ``--map`` file up to date: it is told each new
value of the program's obstacle signal (``changed``, from ``Watched``), and writes the
latest one at the next multiple of ``period`` seconds of the run's clock (on a virtual
clock those are exact times, so a lockstep run writes the same files every time), in a
thread of its own so that the controller never waits for a large map or a slow disk, and
once more when the run ends (``scarab run`` closes it last, after the robots' stop).  Its writes produce no events, so a recording and its replay
are the same with or without it.  A map that has not changed since its last write is
not written again, and while nothing changes the saver schedules nothing, so a run on
scripted inputs still ends when its inputs do.
"""
from __future__ import annotations

import math
import os
import threading
import time
from typing import Any, Iterable

from ..errors import ScarabError
from ..lib.errors import MapFormatError
from ..lib.points import parse, show
from .source import Bus, Source

#: seconds of the run's clock between two saves (report 3.7)
PERIOD = 5.0


class MapFileError(ScarabError):
    """A map file that cannot be read or used: where (``path:line:col`` for a bad entry) and what."""

    def __init__(self, path: str, message: str, line: int | None = None, col: int | None = None,
                 text: str | None = None, hint: str | None = None) -> None:
        self.path, self.message, self.line, self.col = path, message, line, col
        self.text, self.hint = text, hint
        where = path if line is None else f"{path}:{line}:{col}"
        super().__init__(f"{where}: {message}")

    def render(self) -> str:
        """``path:line:col: error: message``, the line quoted with a caret under the entry, and the hint."""
        if self.line is None:
            out = f"error: {self}"
        else:
            out = f"{self.path}:{self.line}:{self.col}: error: {self.message}"
            lines = (self.text or "").splitlines()
            if 1 <= self.line <= len(lines):
                shown = lines[self.line - 1]
                if len(shown) <= 120:  # a whole map is one long line: quote it only when short
                    out += f"\n    {shown}\n    {' ' * (self.col - 1)}^"
        return out + (f"\n  hint: {self.hint}" if self.hint else "")


def read_map(path: str, must_exist: bool) -> list[tuple[float, float]]:
    """The points of the map file ``path`` (none when it does not exist and need not).

    Raises:
        MapFileError: the file cannot be read, is missing while ``must_exist``, or has a
            bad entry (located by line and column, with the entry's number).
    """
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        if must_exist:
            raise MapFileError(path, "no such map file", hint="--mapro reads an existing map; "
                               "--map FILE starts an empty one and writes it") from None
        return []
    except (OSError, UnicodeDecodeError) as exc:
        raise MapFileError(path, f"cannot read the map: {exc}") from None
    try:
        points = parse(text)
    except MapFormatError as exc:
        raise MapFileError(path, f"map entry {exc.index} (character {exc.offset}): {exc.reason}",
                           exc.line, exc.col, text, "a map is x,y pairs joined by ';', e.g. 0,0;10,20") from None
    return points.items()


def check_writable(path: str) -> None:
    """Refuse, before the run, a map path whose directory does not exist or is not writable.

    Raises:
        MapFileError: naming the directory.
    """
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise MapFileError(path, f"the map's directory {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise MapFileError(path, f"the map's directory {folder} is not writable",
                           hint="--mapro FILE reads a map without writing it")


#: points turned into text between two looks at the interpreter lock
CHUNK = 500


def _text(points: Iterable) -> str:
    """The map text of ``points``, a chunk at a time: a save in ``MapSaver``'s thread lets
    the controller's thread run between chunks (100,000 points take about 0.1 s of CPU)."""
    items, parts = list(points), []
    for i in range(0, len(items), CHUNK):
        parts.append(show(items[i:i + CHUNK]))
        time.sleep(0)
    return ";".join(parts)


def write_map(path: str, points: Iterable) -> None:
    """Write ``points`` to ``path`` atomically: a temporary file beside it, synced, then renamed over it.

    Raises:
        OSError: the file cannot be written (the old map, if any, is untouched).
    """
    text = _text(points)
    fd, tmp = _temporary(path)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _temporary(path: str) -> tuple[int, str]:
    """A new file beside ``path``, created with the umask's mode (as the map itself would be)."""
    folder, base = os.path.split(os.path.abspath(path))
    n = 0
    while True:
        tmp = os.path.join(folder, f".{base}.{os.getpid()}.{n}.tmp")
        try:
            return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), tmp
        except FileExistsError:  # left by a process killed while writing, with our pid then
            n += 1


class MapSaver(Source):
    """Saves one signal's points to a map file every ``period`` seconds of the run, and at its end.

    Args:
        path: the map file (``--map FILE``).
        signal: the plan's name of the obstacle signal (``obstacles``, ``m.obstacles``).
        period: seconds of the run's clock between saves.
    """

    def __init__(self, path: str, signal: str, period: float = PERIOD) -> None:
        self.path, self.signal, self.period = path, signal, period
        self.name = f"map:{path}"
        self._bus: Bus | None = None
        self._value: Any = None
        self._due: float | None = None
        self._seen = False
        # the saves while the run goes on are written by a thread, so that a large map never
        # holds up a reaction (values are immutable: the thread reads the one it was given)
        self._lock = threading.Lock()
        self._writer: threading.Thread | None = None
        self._pending: Any = None

    def open(self, bus: Bus, wanted: frozenset[str]) -> None:
        self._bus = bus

    def changed(self, t: float, name: str, value: Any) -> None:
        """A new value of the signal at time ``t`` (``Watched``'s report); the first is the map read."""
        if name != self.signal:
            return
        self._value = value
        if not self._seen:  # the start tick: the points the file gave, nothing new to write
            self._seen = True
            return
        if self._due is None:
            self._due = (math.floor(t / self.period) + 1) * self.period
            if self._bus is not None:
                self._bus.wake()  # called in the engine's thread: it asks next_due again

    def next_due(self) -> float | None:
        return self._due

    def fire(self, now: float) -> list:
        self._due = None
        with self._lock:
            self._pending = self._value  # a write still going takes it next: at most one waits
            if self._writer is None:
                self._writer = threading.Thread(target=self._write_pending, name=self.name, daemon=True)
                self._writer.start()
        return []

    def close(self, reason: str) -> None:
        """The last save, in the closing thread, after any the writer thread has (the run has ended)."""
        self._due = None
        with self._lock:
            writer, self._pending = self._writer, None
        if writer is not None:
            writer.join()
        if self._seen:  # else the run ended before it started: keep the file as it is
            self._write(self._value)

    def _write_pending(self) -> None:
        while True:
            with self._lock:
                value, self._pending = self._pending, None
                if value is None:
                    self._writer = None
                    return
            self._write(value)

    def _write(self, value: Any) -> None:
        try:
            write_map(self.path, value)
        except OSError as exc:
            if self._bus is not None:
                self._bus.warn(self.name, f"cannot write the map: {exc}")


__all__ = ["MapFileError", "MapSaver", "PERIOD", "check_writable", "read_map", "write_map"]
