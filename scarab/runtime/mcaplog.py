"""Logs as MCAP files, with JSON messages and JSON Schemas, for Foxglove-compatible viewers.

One channel per input (``/input/NAME``), output (``/output/NAME``), recorded signal
(``/signal/NAME``) and robot of the ground truth (``/truth/LABEL``); each message is
``{"t": seconds, "value": ...}`` (truth: ``{"t", "x", "y", ...}``, see ``TRUTH_FIELDS``),
its schema made from the Scarab type (``typeschema``).  For viewers' 3D panels, the
truth is also a ``foxglove.PoseInFrame`` per robot (``/truth/LABEL/pose``, metres, frame
``world``), the walls a ``foxglove.SceneUpdate`` (``/world``), and a recorded
``position`` signal a pose in frame ``odom`` placed at the robot's start (``/tf``).
The log's header (the JSON-lines log's first line) is the attachment
``scarab/header.json``; a message's ``sequence`` is its place in the whole log, so
replay takes inputs in the order they ran.  A swap of plans is a message on ``/swap``,
``{"t": seconds, "plan": ...}``; the inputs and outputs the new plan adds get their
channels then.  See docs/logs.md.
"""
from __future__ import annotations

import json
import math
import os
import struct
from typing import Any, Mapping

from .. import limits
from ..errors import UsageError
from ..files import FileError, parse_json
from .logbase import TRUTH_FIELDS, GroundTruth, Log, Recording, Records, check_header
from .typecheck import EventsError
from .typeschema import DIALECT, message_schema
from .values import to_json
from .watch import find_signal

HEADER_NAME = "scarab/header.json"
END_NAME = "scarab_end"
#: one encoder for every message (json.dumps with options builds a new one per call)
_encode = json.JSONEncoder(separators=(",", ":"), allow_nan=False).encode


def _mcap() -> None:
    """Raise a UsageError that names the pip command when the ``mcap`` package is missing."""
    try:
        import mcap  # noqa: F401
    except ImportError:
        raise UsageError("MCAP logs need the 'mcap' package, which is not installed",
                         "pip install 'scarab[mcap]' (or record a JSON-lines log: --record run.log)") from None


# ---- schemas of the viewer-friendly channels --------------------------------------------

def _obj(props: dict, **extra) -> dict:
    return {"type": "object", "properties": props, "required": list(props)} | extra


_NUM = {"type": "number"}
_DEFS = {
    "Time": _obj({"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}}),
    "Vector3": _obj({"x": _NUM, "y": _NUM, "z": _NUM}),
    "Quaternion": _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM}),
    "Pose": _obj({"position": {"$ref": "#/$defs/Vector3"}, "orientation": {"$ref": "#/$defs/Quaternion"}}),
    "Color": _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM}),
}
_LINE = _obj({"type": {"type": "integer", "enum": [0, 1, 2], "description": "0 strip, 1 loop, 2 list"},
              "pose": {"$ref": "#/$defs/Pose"}, "thickness": _NUM, "scale_invariant": {"type": "boolean"},
              "points": {"type": "array", "items": {"$ref": "#/$defs/Vector3"}},
              "color": {"$ref": "#/$defs/Color"}})
_EMPTY = {"type": "array", "maxItems": 0}
_ENTITY = _obj({"timestamp": {"$ref": "#/$defs/Time"}, "frame_id": {"type": "string"}, "id": {"type": "string"},
                "lifetime": {"$ref": "#/$defs/Time"}, "frame_locked": {"type": "boolean"},
                "lines": {"type": "array", "items": _LINE},
                **{k: _EMPTY for k in ("metadata", "arrows", "cubes", "spheres", "cylinders", "triangles",
                                       "texts", "models")}})


def _foxglove(name: str, props: dict) -> dict:
    return {"$schema": DIALECT, "title": name, "$defs": _DEFS} | _obj(props)


FOXGLOVE_SCHEMAS = {
    "foxglove.PoseInFrame": _foxglove("foxglove.PoseInFrame", {
        "timestamp": {"$ref": "#/$defs/Time"}, "frame_id": {"type": "string"}, "pose": {"$ref": "#/$defs/Pose"}}),
    "foxglove.FrameTransform": _foxglove("foxglove.FrameTransform", {
        "timestamp": {"$ref": "#/$defs/Time"}, "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"}, "translation": {"$ref": "#/$defs/Vector3"},
        "rotation": {"$ref": "#/$defs/Quaternion"}}),
    "foxglove.SceneUpdate": _foxglove("foxglove.SceneUpdate", {
        "deletions": _EMPTY, "entities": {"type": "array", "items": _ENTITY}}),
}
TRUTH_SCHEMA = {"$schema": DIALECT, "title": "scarab.Truth"} | _obj(
    {"t": _NUM, **{k: _NUM for k in TRUTH_FIELDS}},
    additionalProperties=False,
    description="ground truth of one robot: x, y and distance in mm, heading in rad, contacts "
                "(collisions so far) and contact_time (seconds in contact so far)")

SWAP_SCHEMA = {"$schema": DIALECT, "title": "scarab.Swap"} | _obj(
    {"t": _NUM, "plan": {"type": "object"}}, additionalProperties=False,
    description="a swap of plans during the run (scarab run --watch): the whole new plan, as scarab build writes it")


def _stamp(t: float) -> dict:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _ns(t: float) -> int:
    return max(0, int(round(t * 1e9)))


def _quat(a: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(a / 2), "w": math.cos(a / 2)}


def _pose(t: float, frame: str, x_mm: float, y_mm: float, a: float) -> dict:
    return {"timestamp": _stamp(t), "frame_id": frame,
            "pose": {"position": {"x": x_mm / 1000, "y": y_mm / 1000, "z": 0.0}, "orientation": _quat(a)}}


def _scene(drawing: dict) -> dict:
    """The world's walls as one SceneEntity of lines (metres), frame ``world``."""
    def p(x, y):
        return {"x": x / 1000, "y": y / 1000, "z": 0.0}

    grey = {"r": 0.3, "g": 0.3, "b": 0.3, "a": 1.0}
    ident = {"position": p(0, 0), "orientation": _quat(0.0)}
    lines = []
    segs = drawing.get("segments", [])
    if segs:
        lines.append({"type": 2, "pose": ident, "thickness": 0.004, "scale_invariant": False,
                      "points": [q for x1, y1, x2, y2, _ in segs for q in (p(x1, y1), p(x2, y2))], "color": grey})
    for poly in drawing.get("polygons", []):
        lines.append({"type": 1, "pose": ident, "thickness": 0.004, "scale_invariant": False,
                      "points": [p(x, y) for x, y in poly], "color": grey})
    entity = {"timestamp": _stamp(0.0), "frame_id": "world", "id": "walls", "lifetime": _stamp(0.0),
              "frame_locked": False, "lines": lines,
              **{k: [] for k in ("metadata", "arrows", "cubes", "spheres", "cylinders", "triangles", "texts", "models")}}
    return {"deletions": [], "entities": [entity]}


# ---- writing ------------------------------------------------------------------------------

class McapRecorder(Recording):
    """Writes a run as MCAP (see the module docstring), to a temporary file renamed at the end."""

    def __init__(self, path: str, header: dict, truth: GroundTruth | None = None) -> None:
        _mcap()
        from mcap.writer import Writer

        from .. import __version__

        super().__init__(path, header, truth)
        plan = header["plan"]
        self.fh = open(self.tmp, "wb")
        self.w = Writer(self.fh)
        self.w.start(profile="", library=f"scarab {__version__}")
        self._seq = 0
        self._topics: dict[tuple[str, str], int] = {}
        self._schemas: dict[str, int] = {}
        types = {n["name"]: n["type"] for n in plan["nodes"]}
        self._io_channels(plan)
        for name in header.get("signals", []):
            self._channel("signal", name, message_schema(f"scarab.signal.{name}", types[name]))
        robots = header.get("truth", {}).get("robots", [])
        for r in robots:
            self._channel("truth", r["label"], TRUTH_SCHEMA)
            self._channel("pose", r["label"], FOXGLOVE_SCHEMAS["foxglove.PoseInFrame"], f"/truth/{r['label']}/pose")
        self.w.add_attachment(0, 0, HEADER_NAME, "application/json",
                              json.dumps(header, sort_keys=True).encode("utf-8"))
        world = header.get("world")
        self.w.add_metadata("scarab", {"scarab_log": str(header["scarab_log"]), "spec": str(plan.get("spec", "")),
                                       "plan_path": str(plan.get("path", "")),
                                       "world": str(world["name"]) if world else "",
                                       "seed": str(world["seed"]) if world else ""})
        if world and world.get("drawing"):
            cid = self._channel("scene", "world", FOXGLOVE_SCHEMAS["foxglove.SceneUpdate"], "/world")
            self._put(cid, 0.0, _scene(world["drawing"]))
        self._odom = self._odometry(header, robots)

    def _io_channels(self, plan: dict) -> None:
        """A channel for each input and output of ``plan`` that has none yet."""
        for name, spec in plan["inputs"].items():
            if ("input", name) not in self._topics:
                self._channel("input", name, message_schema(f"scarab.input.{name}", spec["type"], finite=True))
        for name in plan.get("outputs", {}):
            if ("output", name) not in self._topics:
                node = plan["nodes"][plan["outputs"][name]]
                self._channel("output", name, message_schema(f"scarab.output.{name}", node["type"]))

    def _odometry(self, header: dict, robots: list) -> str | None:
        """The recorded ``position`` signal, drawn as a pose in ``odom`` placed at the robot's start."""
        plan = header["plan"]
        name = find_signal(plan, "position")
        if name is None or name not in header.get("signals", []):
            return None
        if next(n["type"] for n in plan["nodes"] if n["name"] == name) != "(Float, Float, Float)":
            return None  # not the odometry's (x, y, heading): nothing a pose can show
        self._channel("odometry", "pose", FOXGLOVE_SCHEMAS["foxglove.PoseInFrame"], "/odometry/pose")
        driven = [r for r in robots if r.get("spec_robot") is not None]
        world = header.get("world")
        if len(driven) == 1 and world:
            x, y, a = world["drawing"]["robots"][driven[0]["index"]]["start"]
            cid = self._channel("tf", "tf", FOXGLOVE_SCHEMAS["foxglove.FrameTransform"], "/tf")
            self._put(cid, 0.0, {"timestamp": _stamp(0.0), "parent_frame_id": "world", "child_frame_id": "odom",
                                 "translation": {"x": x / 1000, "y": y / 1000, "z": 0.0}, "rotation": _quat(a)})
        return name

    def _channel(self, kind: str, name: str, schema: dict, topic: str | None = None) -> int:
        title = schema["title"]
        sid = self._schemas.get(title)
        if sid is None:
            sid = self._schemas[title] = self.w.register_schema(
                title, "jsonschema", json.dumps(schema, sort_keys=True).encode("utf-8"))
        cid = self.w.register_channel(topic or f"/{kind}/{name}", "json", sid)
        self._topics[(kind, name)] = cid
        return cid

    def _put(self, cid: int, t: float, msg: dict) -> None:
        ns = _ns(t)
        self.w.add_message(cid, ns, _encode(msg).encode("utf-8"), ns, self._seq)
        self._seq += 1

    def _write(self, kind: str, t: float, name: str, value: Any) -> None:
        self._put(self._topics[(kind, name)], t, {"t": t, "value": to_json(value)})
        if name == self._odom and kind == "signal":
            x, y, a = value
            self._put(self._topics[("odometry", "pose")], t, _pose(t, "odom", x, y, a))

    def _write_truth(self, t: float, label: str, sample: dict) -> None:
        self._put(self._topics[("truth", label)], t, {"t": t, **sample})
        self._put(self._topics[("pose", label)], t, _pose(t, "world", sample["x"], sample["y"], sample["heading"]))

    def _write_swap(self, t: float, plan: dict) -> None:
        cid = self._topics.get(("swap", ""))
        if cid is None:
            cid = self._channel("swap", "", SWAP_SCHEMA, "/swap")
        self._put(cid, t, {"t": t, "plan": plan})
        self._io_channels(plan)  # after the swap's message, so a reader knows the plan first

    def _write_end(self, t: float, reason: str) -> None:
        self.w.add_metadata(END_NAME, {"t_end": repr(float(t)), "reason": reason})

    def _closed(self) -> bool:
        return self.fh.closed

    def _finish(self) -> None:
        self.w.finish()
        self.fh.flush()
        os.fsync(self.fh.fileno())
        self.fh.close()


# ---- reading ------------------------------------------------------------------------------

class _Counting:
    """A read-only file that remembers how far it was read (where a damaged file broke)."""

    def __init__(self, fh) -> None:
        self.fh, self.pos = fh, 0

    def read(self, n: int = -1) -> bytes:
        data = self.fh.read(n)
        self.pos += len(data)
        return data

    def readinto(self, b) -> int:
        n = self.fh.readinto(b)
        self.pos += n or 0
        return n


def _why(exc: Exception) -> str:
    from mcap.exceptions import EndOfFile

    if isinstance(exc, (EndOfFile, EOFError, struct.error)):
        return "the file ends too early, it was cut short"
    return str(exc) or exc.__class__.__name__


def read_mcap(path: str) -> Log:
    """Read an MCAP log that Scarab wrote.

    Raises:
        EventsError: damaged (with the byte where reading broke), or not written by Scarab.
        UsageError: the ``mcap`` package is missing.
    """
    _mcap()
    from mcap.records import Attachment, Channel, Message, Metadata
    from mcap.stream_reader import StreamReader

    header_data, end = None, None
    channels: dict[int, str] = {}
    messages: list[tuple[int, str, bytes]] = []
    with open(path, "rb") as raw:
        fh = _Counting(raw)
        try:
            for rec in StreamReader(fh, validate_crcs=True).records:
                if isinstance(rec, Message):
                    messages.append((rec.sequence, channels.get(rec.channel_id, ""), rec.data))
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec.topic
                elif isinstance(rec, Attachment) and rec.name == HEADER_NAME:
                    header_data = rec.data
                elif isinstance(rec, Metadata) and rec.name == END_NAME:
                    end = rec.metadata
        except Exception as exc:  # noqa: BLE001 - any failure to parse binary data is damage
            raise EventsError(f"{path}: damaged MCAP file (reading stopped at byte {fh.pos}: {_why(exc)})") from None
    if header_data is None:
        raise EventsError(f"{path}: an MCAP file, but not a Scarab log (it has no '{HEADER_NAME}' attachment)")
    try:
        header = parse_json(header_data.decode("utf-8"), limits.JSON_DEPTH)
    except (UnicodeDecodeError, FileError) as exc:
        raise EventsError(f"{path}: damaged MCAP file (its '{HEADER_NAME}' is not JSON: {exc})") from None
    log = Log(path, check_header(header, f"{path}: {HEADER_NAME}", path), format="mcap")
    records = Records(log, f"{path}: {HEADER_NAME}")
    for seq, topic, data in sorted(messages, key=lambda m: m[0]):
        kind, _, name = topic[1:].partition("/")
        if kind not in ("input", "output", "signal", "truth", "swap") or "/" in name:
            continue  # the viewers' channels (poses, scene, tf)
        where = f"{path}: message {seq} on {topic}"
        try:
            msg = parse_json(data.decode("utf-8"), limits.JSON_DEPTH)
        except (UnicodeDecodeError, FileError):
            msg = None
        if not isinstance(msg, dict):
            raise EventsError(f"{where}: damaged message (not {{\"t\": seconds, ...}})")
        payload = msg if kind == "truth" else msg.get("plan") if kind == "swap" else msg.get("value")
        records.add(kind, msg.get("t"), name, payload, where)
    if end is not None:
        where = f"{path}: {END_NAME}"
        if not isinstance(end, Mapping):
            raise EventsError(f"{where}: damaged MCAP file (its end has no time)")
        try:
            t_end = float(end.get("t_end"))
        except (TypeError, ValueError):
            raise EventsError(f"{where}: damaged MCAP file (its end has no time)") from None
        records.add("end", t_end, str(end.get("reason", "")), None, where)
    return log


__all__ = ["FOXGLOVE_SCHEMAS", "HEADER_NAME", "McapRecorder", "SWAP_SCHEMA", "TRUTH_SCHEMA", "read_mcap"]
