"""The robot's signals as the compiler sees them (see docs/robot-io.md)."""
from __future__ import annotations

ROBOT_INPUTS: dict[str, tuple[str, object]] = {
    "infrared": ("List Int", [0] * 8),
    "light": ("List Int", [500] * 8),
    "wheels": ("{left: Int, right: Int}", {"left": 0, "right": 0}),
    "wheels_mm": ("{left: Float, right: Float}", {"left": 0.0, "right": 0.0}),
    "speed": ("{left: Int, right: Int}", {"left": 0, "right": 0}),
    "status": ("{left_target: Int, left_mode: Int, left_error: Int, right_target: Int, right_mode: Int, right_error: Int}",
               {"left_target": 0, "left_mode": 0, "left_error": 0, "right_target": 0, "right_mode": 0, "right_error": 0}),
    "link": ("{connected: Bool, latency_ms: Float, errors: Int}", {"connected": False, "latency_ms": 0.0, "errors": 0}),
}

#: outputs a robot takes; motors' fields may be Int or Float (the robot rounds)
ROBOT_OUTPUTS = ("motors", "leds")
MOTOR_LIMIT = 127
