"""What both log formats share: the header, the truth's fields, the writer's frame, a log read back.

``record`` writes and reads JSON-lines logs and picks the format; ``mcaplog`` does the
same for MCAP.  Both build on this module, so neither imports the other.
"""
from __future__ import annotations

import os
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, Sequence

from .typecheck import EventsError, check_value, parse, short

#: The version of both formats: what a log may hold, documented in docs/logs.md.
LOG_VERSION = 1

#: The name of a swap of plans among a log's events, ``(t, SWAP, plan)``: no input can have it.
SWAP = object()

#: What a ground-truth sample holds for one robot (mm, radians, seconds; counts since t = 0).
TRUTH_FIELDS = ("x", "y", "heading", "distance_mm", "contacts", "contact_time")


class GroundTruth(Protocol):
    """What the world knows and the controller does not (the simulator's side of a run)."""

    #: one label per robot, in the order ``sample`` returns them (``robot``, ``west``...)
    labels: Sequence[str]

    def now(self) -> float:
        """The time of the world's present (it may lag the engine's clock between refreshes)."""

    def sample(self) -> Sequence[Mapping[str, float]]:
        """One mapping per robot with the ``TRUTH_FIELDS``."""


def make_header(plan: dict, params: Mapping[str, str] | None = None, *, world: dict | None = None,
                truth_robots: Sequence[Mapping[str, Any]] = (), signals: Sequence[str] = (),
                constants: Mapping[str, Mapping[str, Any]] | None = None) -> dict:
    """The header both log formats carry: enough to replay (plan, params, constants) and to draw a run.

    Args:
        plan: the plan that ran.
        params: the ``--param`` overrides, for the record.
        constants: the robot constants the program was given (``Program.constants``), which
            a replay gives it again.
        world: ``{"file": ..., "seed": ..., "world": the world as data}`` of a simulated run.
        truth_robots: ``{"label", "index", "spec_robot"}`` per robot the truth samples.
        signals: the signals recorded beside the inputs and outputs.
    """
    # "ends": the log's last record is the run's end, so a log without one was cut short
    header: dict[str, Any] = {"scarab_log": LOG_VERSION, "plan": plan, "params": dict(params or {}), "ends": True}
    if world is not None:
        header["world"] = world
    if truth_robots:
        header["truth"] = {"robots": [dict(r) for r in truth_robots], "sampled": "at every sensor refresh"}
    if signals:
        header["signals"] = list(signals)
    if constants:
        header["constants"] = {r: dict(c) for r, c in constants.items()}
    return header


class Recording(ABC):
    """A log being written: inputs (``event``), outputs, signals and ground truth.

    The engine calls ``event`` for every input, before the program runs it, and ``swap``
    for every swap of plans, before the swap's outputs; the run's sinks call ``output``; a ``Watched`` program calls ``signal``; the simulator calls
    ``sample_truth`` after each sensor refresh, and ``close`` samples once more at the
    end.  ``close`` finishes the file and renames it into place.
    """

    def __init__(self, path: str, header: dict, truth: GroundTruth | None = None) -> None:
        self.path, self.tmp, self.header = path, f"{path}.part", header
        self._truth = truth
        self._truth_t: float | None = None

    def event(self, t: float, name: str, value: Any) -> None:
        self._write("input", t, name, value)

    def output(self, t: float, name: str, value: Any) -> None:
        self._write("output", t, name, value)

    def signal(self, t: float, name: str, value: Any) -> None:
        self._write("signal", t, name, value)

    def swap(self, t: float, plan: dict) -> None:
        """The run swapped to ``plan`` at ``t`` (``Engine.swap``): a replay swaps there too."""
        self._write_swap(t, plan)

    def sample_truth(self) -> None:
        """Write one ground-truth sample per robot, unless the world has not moved since the last."""
        truth = self._truth
        if truth is None or truth.now() == self._truth_t:
            return
        self._truth_t = now = truth.now()
        for label, sample in zip(truth.labels, truth.sample()):
            self._write_truth(now, label, {k: sample[k] for k in TRUTH_FIELDS})

    def close(self, t_end: float | None = None, reason: str | None = None) -> None:
        """Finish the log (after a failed run too: what it holds is complete) and rename it into place.

        Args:
            t_end: when the run ended, so a replay stops there (timers fire after the last input).
            reason: why it ended (``duration``, ``interrupted``...), for the record.
        """
        if self._closed():
            return
        self.sample_truth()
        if t_end is not None:
            self._write_end(t_end, reason or "")
        self._finish()
        os.replace(self.tmp, self.path)

    @abstractmethod
    def _write(self, kind: str, t: float, name: str, value: Any) -> None:
        """One input, output or signal value (a runtime value)."""

    @abstractmethod
    def _write_truth(self, t: float, label: str, sample: dict) -> None:
        """One robot's ground truth at ``t``."""

    @abstractmethod
    def _write_swap(self, t: float, plan: dict) -> None:
        """A swap of plans, with the whole new plan."""

    @abstractmethod
    def _write_end(self, t: float, reason: str) -> None:
        """The end of the run."""

    @abstractmethod
    def _closed(self) -> bool: ...

    @abstractmethod
    def _finish(self) -> None:
        """Write what is left, flush and sync the temporary file, close it."""


@dataclass
class Log:
    """A log read back: its header and what it holds, each in time order.

    ``events`` are runtime values checked against the plan's input types (what replay
    feeds the program), and the swaps of plans as ``(t, SWAP, plan)``; ``outputs`` and ``signals`` are JSON values as recorded;
    ``truth`` is ``(t, label, sample)`` with the ``TRUTH_FIELDS``.
    """

    path: str
    header: dict
    events: list[tuple[float, str, Any]] = field(default_factory=list)
    outputs: list[tuple[float, str, Any]] = field(default_factory=list)
    signals: list[tuple[float, str, Any]] = field(default_factory=list)
    truth: list[tuple[float, str, dict]] = field(default_factory=list)
    #: when the run ended (None in logs from before Scarab wrote it), and why
    end: float | None = None
    end_reason: str = ""
    format: str = "jsonl"

    @property
    def plan(self) -> dict:
        return self.header["plan"]

    @property
    def cut_short(self) -> bool:
        """Its header says it ends with the run's end, and it does not: the rest is missing."""
        return self.end is None and self.header.get("ends") is True

    @property
    def world(self) -> dict | None:
        """``{"file", "seed", "world"}`` when the run was simulated."""
        return self.header.get("world")


#: what a header may hold besides its version and plan, and the type each must have
_HEADER_FIELDS = {"params": dict, "world": dict, "truth": dict, "signals": list, "ends": bool, "constants": dict}


def check_header(header: Any, where: str, path: str) -> dict:
    """The header of a log, or an EventsError that says what is wrong with it."""
    if not isinstance(header, dict) or "scarab_log" not in header:
        raise EventsError(f"{where}: not a Scarab log (record one with 'scarab run ... --record {path}')")
    version = header["scarab_log"]
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise EventsError(f"{where}: not a Scarab log: 'scarab_log' is {short(version)}, not a version number")
    if version > LOG_VERSION:
        raise EventsError(f"{where}: this log was written by a newer Scarab (log version {version}; "
                          f"this one reads version {LOG_VERSION}): upgrade Scarab to read it")
    if not isinstance(header.get("plan"), dict) or not isinstance(header["plan"].get("inputs"), dict):
        raise EventsError(f"{where}: the log's header has no plan: the log is damaged")
    for key, kind in _HEADER_FIELDS.items():
        if key in header and not isinstance(header[key], kind):
            raise EventsError(f"{where}: the log's header is damaged ('{key}' is {short(header[key])})")
    for robot, values in header.get("constants", {}).items():  # robot -> name -> value
        if not isinstance(values, dict):
            raise EventsError(f"{where}: the log's header is damaged (the constants of robot '{robot}' are "
                              f"{short(values)})")
    return header


def check_swap(plan: Any, where: str) -> dict:
    """The plan of a swap record (its digest is checked when it runs)."""
    if not isinstance(plan, dict) or not isinstance(plan.get("inputs"), dict):
        raise EventsError(f"{where}: damaged swap in log (no plan)")
    return plan


def check_truth(obj: Mapping[str, Any], where: str) -> dict:
    """The ``TRUTH_FIELDS`` of a truth record, each a finite number."""
    out = {}
    for k in TRUTH_FIELDS:
        v = obj.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not -1e300 < v < 1e300:
            raise EventsError(f"{where}: damaged truth record ('{k}' is {short(v)}, not a number)")
        out[k] = v
    return out


def check_time(t: Any, where: str, log: bool = False) -> float:
    """A record's time in seconds: a finite number >= 0 (``log``: said as a log's damage)."""
    if isinstance(t, bool) or not isinstance(t, (int, float)) or not 0 <= t < 1e300:
        if log:
            raise EventsError(f"{where}: damaged line in log ('t' is {short(t)}, not a time in seconds)")
        raise EventsError(f"{where}: 't' must be a number of seconds >= 0, not {short(t)}")
    return float(t)


def input_types(plan: dict, where: str) -> dict[str, str]:
    """Input name -> type text of a plan's inputs, each a type (EventsError for a damaged plan)."""
    out = {}
    for name, spec in plan["inputs"].items():
        text = spec.get("type") if isinstance(spec, dict) else None
        try:
            parse(text)
        except ValueError:
            raise EventsError(f"{where}: the log's plan is damaged (input '{name}' has no type)") from None
        out[name] = text
    return out


class Records:
    """A log's records, each checked as it is read; both formats read through it.

    Inputs must be of the plan's inputs (the one in force: a swap changes them) and in
    time order, every time a number of seconds, every name text; the end of the run is
    the last record, and no input comes after it.
    """

    def __init__(self, log: Log, where: str) -> None:
        self.log = log
        self.types = input_types(log.plan, where)
        self.last = 0.0  # the time of the last input

    def add(self, kind: str, t: Any, name: Any, payload: Any, where: str) -> None:
        """One record; ``payload`` is the value (or the truth sample, the swap's plan)."""
        log = self.log
        t = check_time(t, where, log=True)
        if log.end is not None:
            raise EventsError(f"{where}: a record after the end of the run: the log is damaged")
        if kind == "swap":
            plan = check_swap(payload, where)
            self.types = input_types(plan, where)  # the inputs from here on
            log.events.append((t, SWAP, plan))
            return
        if not isinstance(name, str):
            raise EventsError(f"{where}: damaged line in log (the {kind}'s name is {short(name)})")
        if kind == "input":
            if name not in self.types:
                known = ", ".join(sorted(self.types)) or "none"
                raise EventsError(f"{where}: the log's plan has no input '{name}' (its inputs: {known}): "
                                  "the log is damaged")
            if t < self.last:
                raise EventsError(f"{where}: inputs must be in time order ({t:g} comes after {self.last:g})")
            self.last = t
            log.events.append((t, name, check_value(payload, self.types[name], where)))
        elif kind == "output":
            log.outputs.append((t, name, payload))
        elif kind == "signal":
            log.signals.append((t, name, payload))
        elif kind == "truth":
            if not isinstance(payload, Mapping):
                raise EventsError(f"{where}: damaged truth record")
            log.truth.append((t, name, check_truth(payload, where)))
        elif kind == "end":
            if t < self.last:
                raise EventsError(f"{where}: the run ends at {t:g} s, before its last input ({self.last:g} s)")
            log.end, log.end_reason = t, name


__all__ = ["LOG_VERSION", "SWAP", "TRUTH_FIELDS", "GroundTruth", "Log", "Records", "Recording", "check_header",
           "check_swap", "check_time", "check_truth", "input_types", "make_header"]
