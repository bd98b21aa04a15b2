"""A robot's constants: its figures as names a spec can read (``axle``, ``ir_calibration``...).

They depend on the robot model, its profile and the command-line options, so they are
not in a plan (one plan runs on a robot, on the simulator server and in lockstep): a
plan lists the ones it reads, and the program is given their values when it starts
(``Program(plan, constants=...)``; by default the model's).  A recording writes them
into its header, so a replay uses the same values.  Like sensors they need no
declaration and are qualified per robot (``left.axle``).  ``CONSTANTS`` is the table
(name, Scarab type, meaning); ``values`` gives them for a model and the figures a
profile and the options set.  docs/robot-io.md shows the table; a test keeps it in step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ..errors import ScarabError
from .model import RobotModel


class ConstantsError(ScarabError, ValueError):
    """A robot constant given a value of the wrong type, or one that does not exist."""


@dataclass(frozen=True)
class Constant:
    """One robot constant: its name in specs, its Scarab type and what it is."""

    name: str
    type: str
    doc: str


CONSTANTS: dict[str, Constant] = {c.name: c for c in (
    Constant("axle", "Float", "mm between the wheels (profile `axle_mm`, `--axle`)"),
    Constant("mm_per_pulse", "Float", "mm a wheel travels per encoder pulse (`--mm-per-pulse`)"),
    Constant("max_speed", "Int", "wheel speed commands are clamped to +-this, in speed units (`--max-speed`)"),
    Constant("speed_unit", "Float", "mm/s per unit of a wheel speed command"),
    Constant("robot_radius", "Float", "mm from the robot's centre to its edge"),
    Constant("ir_max_dist", "Float",
             "mm up to which an IR distance is trusted (`--ir-max-accurate-dist`); a sensor whose "
             "computed distance is at or beyond it sees nothing"),
    Constant("ir_calibration", "List {kind: Tag, a: Float, b: Float}",
             "per IR sensor, its reading -> distance fit: `Lin` d = a + b r, `Exp` d = a e^(b r) "
             "(`--ir-lin-a`, `--ir-N-exp-b`...; `--ir-3-lin-a 100 --ir-3-lin-b 0` disables sensor 3)"),
    Constant("ir_sensors", "List {position: Float, direction: Float}",
             "per IR sensor, its angle around the body (gamma) and the direction it faces (delta), "
             "in radians counter-clockwise from the robot's nose"),
    Constant("saved_map", "List (Float, Float)",
             "the obstacle points of the map file (`--map FILE`, `--mapro FILE`), map frame, mm; "
             "empty without one"),
)}

#: a fit's kind as the profile writes it -> its tag in ``ir_calibration``
FIT_TAGS = {"lin": "Lin", "exp": "Exp"}


def values(model: RobotModel, axle_mm: float | None = None, mm_per_pulse: float | None = None,
           max_speed: int | None = None, ir_max_dist: float | None = None,
           ir_fits: Sequence[tuple[str, float, float]] | None = None,
           saved_map: Sequence[tuple[float, float]] = ()) -> dict[str, Any]:
    """Every constant's value: the model's figures, with those a profile and the options set.

    Args:
        ir_fits: per sensor, ``(kind, a, b)`` with kind ``lin`` or ``exp``.
        saved_map: the map file's points (read by the caller: this layer reads no files).
    """
    cal = model.ir_calibration
    fits = ir_fits if ir_fits is not None else [(cal.kind, cal.a, cal.b)] * model.sensors
    return {
        "axle": float(model.axle_mm if axle_mm is None else axle_mm),
        "mm_per_pulse": float(model.mm_per_pulse if mm_per_pulse is None else mm_per_pulse),
        "max_speed": int(model.motor_limit if max_speed is None else max_speed),
        "speed_unit": float(model.speed_unit_mm_s),
        "robot_radius": float(model.radius_mm),
        "ir_max_dist": float(cal.max_dist if ir_max_dist is None else ir_max_dist),
        "ir_calibration": [{"kind": FIT_TAGS[k], "a": float(a), "b": float(b)} for k, a, b in fits],
        "ir_sensors": [{"position": math.radians(g), "direction": math.radians(d)}
                       for g, d in zip(model.ir_positions_deg, model.ir_directions_deg)],
        "saved_map": [[float(x), float(y)] for x, y in saved_map],  # as JSON writes a tuple
    }


def bind(wanted: Sequence[tuple[str, str]], given: Mapping[str, Mapping[str, Any]] | None,
         defaults: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The values of the constants a plan reads, ``(robot, name)`` pairs (robot ``""``: the default one).

    ``given`` maps a robot to some of its constants; the rest are ``defaults``.  Values
    are not checked here (the runtime checks them against the types).

    Raises:
        ConstantsError: a given constant that does not exist.
    """
    for robot, mine in (given or {}).items():
        unknown = sorted(set(mine) - set(CONSTANTS))
        if unknown:
            who = "the robot" if robot == "" else f"robot '{robot}'"
            raise ConstantsError(f"{who} has no constant '{unknown[0]}' (constants: {', '.join(CONSTANTS)})")
    out: dict[str, dict[str, Any]] = {}
    for robot, name in wanted:
        mine = (given or {}).get(robot, {})
        out.setdefault(robot, {})[name] = mine[name] if name in mine else defaults[name]
    return out


__all__ = ["CONSTANTS", "Constant", "ConstantsError", "FIT_TAGS", "bind", "values"]
