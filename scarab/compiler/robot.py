"""The robot's signals as the compiler sees them (see docs/robot-io.md)."""
from __future__ import annotations

from ..runtime.robot_io import DEFAULTS, INPUT_TYPES, MOTOR_LIMIT, OUTPUTS

ROBOT_INPUTS: dict[str, tuple[str, object]] = {name: (INPUT_TYPES[name], DEFAULTS[name]) for name in INPUT_TYPES}
ROBOT_OUTPUTS = OUTPUTS

__all__ = ["ROBOT_INPUTS", "ROBOT_OUTPUTS", "MOTOR_LIMIT"]
