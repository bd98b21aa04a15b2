"""The robot's input signals and their types: one table for the compiler, the simulator
and the Khepera driver (docs/robot-io.md).  Kept here, with no dependencies, so the run
path can import it without the compiler."""
from __future__ import annotations

#: name -> Scarab type, in the order one simulator refresh emits them
INPUT_TYPES: dict[str, str] = {
    "link": "{connected: Bool, latency_ms: Float, errors: Int}",
    "infrared": "List Int",
    "light": "List Int",
    "wheels": "{left: Int, right: Int}",
    "wheels_mm": "{left: Float, right: Float}",
    "speed": "{left: Int, right: Int}",
    "status": "{left_target: Int, left_mode: Int, left_error: Int, "
              "right_target: Int, right_mode: Int, right_error: Int}",
}

#: the value of each input before its first event
DEFAULTS: dict[str, object] = {
    "link": {"connected": False, "latency_ms": 0.0, "errors": 0},
    "infrared": [0] * 8,
    "light": [500] * 8,  # dark
    "wheels": {"left": 0, "right": 0},
    "wheels_mm": {"left": 0.0, "right": 0.0},
    "speed": {"left": 0, "right": 0},
    "status": {"left_target": 0, "left_mode": 0, "left_error": 0,
               "right_target": 0, "right_mode": 0, "right_error": 0},
}

OUTPUTS = ("motors", "leds")
MOTOR_LIMIT = 127
