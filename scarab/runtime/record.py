"""Scripted inputs, recordings and replay.

An events file is JSON lines, ``{"t": seconds, "input": name, "value": ...}``, in time
order.  A recording is the same format behind a header line that carries the plan
itself, so a replay needs nothing but the log and gives the same outputs bit for bit:
``{"scarab_log": 1, "plan": {...}, "params": {...}, ...}``.  Beside the inputs a log
holds the outputs, chosen signals (``{"t", "signal", "value"}``), the simulator's ground
truth (``{"t", "truth": robot, "x", "y", ...}``) and the run's end (``{"t", "end"}``):
data for pictures and checks, never inputs.  A swap of plans during the run is a line
``{"t": seconds, "swap": plan}`` where the engine took it; ``ReplaySource`` asks for
the swap at the same place.  The same content as MCAP is in ``mcaplog``; ``load_log``
reads both.  Logs are written to a temporary file and renamed
when the run ends, so a crash never leaves a half-written log.  See docs/logs.md.
"""
from __future__ import annotations

import json
import os
from typing import Any, Iterable, Mapping

from .. import limits
from ..errors import UsageError
from ..files import FileError, lines, open_regular, parse_json
from .logbase import (LOG_VERSION, SWAP, TRUTH_FIELDS, GroundTruth, Log, Recording, Records, check_header, check_time,
                      make_header)
from .source import Source
from .typecheck import EventsError, check_value, short
from .values import to_json

__all__ = ["EventsError", "GroundTruth", "LOG_VERSION", "Log", "Recorder", "Recording", "ReplaySource", "SWAP",
           "ScriptedSource", "TRUTH_FIELDS", "load_log", "make_header", "open_recorder", "read_events", "read_log"]


def _convert(value: Any, type_text: str, where: str) -> Any:
    """A JSON value as the runtime value of ``type_text`` (lists/tuples, Int/Float)."""
    return check_value(value, type_text, where)


class ScriptedSource(Source):
    """Input events from a list of (t, name, value), or from an events file."""

    def __init__(self, events: Iterable[tuple[float, str, Any]], name: str = "script", types: Mapping[str, str] | None = None):
        self.name = name
        self.events = sorted(((float(t), i, n, v) for i, (t, n, v) in enumerate(events)), key=lambda e: (e[0], e[1]))
        self._types = dict(types or {})
        self._pos = 0
        self._names = {n for _, _, n, _ in self.events}  # asked for at the start and at every swap

    def provides(self) -> Mapping[str, str]:
        return {n: self._types.get(n, "?") for n in self._names}

    def want(self, wanted: frozenset[str]) -> bool:
        return True  # it has the events it has, whatever the plan reads

    def next_due(self) -> float | None:
        return self.events[self._pos][0] if self._pos < len(self.events) else None

    def fire(self, now: float):
        # one event per call keeps inputs strictly one at a time, in file order
        pos = self._pos
        if pos < len(self.events):
            t, _, n, v = self.events[pos]
            if t <= now:
                self._pos = pos + 1
                return ((n, v),)
        return ()


def _json_lines(path: str, what: str, log: bool = False):
    """(where, value) of each line of a JSON-lines file that is not blank or a comment;
    EventsError naming the line (and column) for a file or a line Scarab cannot read
    (``log``: said as a log's damage, and a first line that is not JSON is not a log)."""
    try:
        fh = open_regular(path, limits.EVENTS_BYTES, what)
    except FileError as exc:
        raise EventsError(exc.message, exc.hint) from None
    with fh:
        number = 0
        try:
            for number, text in lines(fh, limits.LINE_BYTES):
                if not text.strip() or text.lstrip().startswith("#"):
                    continue
                where = f"{path}:{number}"
                try:
                    value = parse_json(text, limits.JSON_DEPTH)
                except FileError as exc:
                    if log and number == 1:
                        value = None  # the header's check says it is not a log
                    elif log:
                        raise EventsError(f"{where}: damaged line in log ({exc.message}, column {exc.col})") from None
                    else:
                        raise EventsError(f"{where}: {exc.message} (column {exc.col})") from None
                yield where, value
        except FileError as exc:  # a line too long, or not UTF-8
            col = f" (column {exc.col})" if exc.col and exc.col > 1 else ""
            raise EventsError(f"{path}:{exc.line}: {exc.message}{col}") from None


def read_events(path: str, input_types: Mapping[str, str]) -> list[tuple[float, str, Any]]:
    """Read and check an events file against the plan's inputs."""
    out = []
    last_t = 0.0
    for where, obj in _json_lines(path, "events file"):
        if isinstance(obj, dict) and "scarab_log" in obj:
            continue
        if not isinstance(obj, dict) or not {"t", "input", "value"} <= obj.keys():
            raise EventsError(f'{where}: expected {{"t": seconds, "input": name, "value": ...}}')
        t, name = check_time(obj["t"], where), obj["input"]
        if t < last_t:
            raise EventsError(f"{where}: events must be in time order ({t:g} comes after {last_t:g})")
        last_t = t
        if not isinstance(name, str) or name not in input_types:
            known = ", ".join(sorted(input_types)) or "none"
            what = f"'{name}'" if isinstance(name, str) else short(name)
            raise EventsError(f"{where}: the spec has no input {what} (its inputs: {known})")
        out.append((t, name, _convert(obj["value"], input_types[name], f"{where}: input '{name}'")))
    return out


# ---- recordings ----------------------------------------------------------------------

class Recorder(Recording):
    """A JSON-lines log: the header line, then one line per input, output, signal or truth sample."""

    def __init__(self, path: str, plan: dict, params: Mapping[str, str] | None = None, *,
                 header: dict | None = None, truth: GroundTruth | None = None) -> None:
        super().__init__(path, header if header is not None else make_header(plan, params), truth)
        self.fh = open(self.tmp, "w", encoding="utf-8")
        self.fh.write(json.dumps(self.header, sort_keys=True) + "\n")

    def _write(self, kind: str, t: float, name: str, value: Any) -> None:
        self.fh.write(json.dumps({"t": t, kind: name, "value": to_json(value)}) + "\n")

    def _write_truth(self, t: float, label: str, sample: dict) -> None:
        self.fh.write(json.dumps({"t": t, "truth": label, **sample}) + "\n")

    def _write_swap(self, t: float, plan: dict) -> None:
        self.fh.write(json.dumps({"t": t, "swap": plan}, sort_keys=True) + "\n")

    def _write_end(self, t: float, reason: str) -> None:
        self.fh.write(json.dumps({"t": t, "end": reason}) + "\n")

    def _closed(self) -> bool:
        return self.fh.closed

    def _finish(self) -> None:
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.fh.close()


def open_recorder(path: str, header: dict, truth: GroundTruth | None = None) -> Recording:
    """A recording in the format the name asks for: MCAP for ``*.mcap``, JSON lines otherwise.

    Raises:
        UsageError: the log cannot be written there, or MCAP and no ``mcap`` package.
    """
    try:
        if path.endswith(".mcap"):
            from .mcaplog import McapRecorder

            return McapRecorder(path, header, truth)
        return Recorder(path, header["plan"], header=header, truth=truth)
    except OSError as exc:
        raise UsageError(f"--record {path}: cannot write the log there: {exc.strerror or exc}") from None


# ---- reading logs --------------------------------------------------------------------

class ReplaySource(ScriptedSource):
    """A log's input events and swaps, in the order they were recorded: a swap is asked for where it was."""

    def provides(self) -> Mapping[str, str]:
        return {n: t for n, t in super().provides().items() if n is not SWAP}

    def open(self, bus, wanted: frozenset[str]) -> None:
        self._bus = bus

    def fire(self, now: float):
        events = super().fire(now)
        if events and events[0][0] is SWAP:
            self._bus.swap(events[0][1])  # taken before the next event, after the timers due by now
            return ()
        return events


MCAP_MAGIC = b"\x89MCAP0\r\n"


def load_log(path: str) -> Log:
    """Read a log of either format (told apart by its first bytes, not its name).

    Raises:
        EventsError: the file cannot be read, is not a log, or is damaged (with where).
        UsageError: an MCAP log and no ``mcap`` package to read it.
    """
    try:
        with open_regular(path, limits.EVENTS_BYTES, "log") as fh:
            magic = fh.read(len(MCAP_MAGIC))
    except FileError as exc:
        raise EventsError(exc.message, exc.hint) from None
    if magic == MCAP_MAGIC:
        from .mcaplog import read_mcap

        return read_mcap(path)
    return _read_jsonl(path)


#: the kinds of a log's lines, by the key that says which (other keys: a later Scarab's, skipped)
_KINDS = ("swap", "input", "output", "signal", "truth", "end")


def _read_jsonl(path: str) -> Log:
    log = records = None
    for where, obj in _json_lines(path, "log", log=True):
        if log is None:  # the first line
            log = Log(path, check_header(obj, f"{path}:1", path))
            records = Records(log, f"{path}:1")
            continue
        if not isinstance(obj, dict):
            raise EventsError(f"{where}: damaged line in log (not a JSON object)")
        kind = next((k for k in _KINDS if k in obj), None)
        if kind is None:
            continue  # a kind of line from a later Scarab
        if kind == "swap":
            records.add("swap", obj.get("t"), None, obj["swap"], where)
        elif kind == "truth":
            records.add("truth", obj.get("t"), obj["truth"], obj, where)
        else:
            records.add(kind, obj.get("t"), obj[kind], obj.get("value"), where)
    if log is None:
        raise EventsError(f"{path}:1: not a Scarab log (it is empty)")
    return log


def read_log(path: str) -> tuple[dict, list[tuple[float, str, Any]], list[tuple[float, str, Any]]]:
    """The plan, the input events (and swaps, ``(t, SWAP, plan)``) and the recorded outputs of a log (``load_log``)."""
    log = load_log(path)
    return log.plan, log.events, log.outputs
