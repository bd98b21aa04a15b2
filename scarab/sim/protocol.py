"""The Khepera II serial protocol, answered by a simulated robot.

One command line in, one reply line out (without its ``\\r\\n``).  Pure: no sockets, no
clock; the server decides when the physics runs and hands this module a robot.
"""
from __future__ import annotations

from typing import Callable

from .lockstep import motion_status
from .physics import SimRobot
from .rays import RobotSensors

VERSION_REPLY = "b,5.02,5.01"
UNKNOWN = "z,Unknown command"
PROTOCOL_ERROR = "z,Protocol error"


class SensorCache:
    """IR and light readings, recomputed at most once per sensor period (like the robot's).

    Args:
        sensors: the robot's sensors.
        period_ticks: the sensor period in physics steps.
        tick: returns the simulation's current step number.
    """

    def __init__(self, sensors: RobotSensors, period_ticks: int, tick: Callable[[], int]) -> None:
        self.sensors, self.period, self.tick = sensors, period_ticks, tick
        self._ir: tuple[int, list[int]] | None = None
        self._light: tuple[int, list[int]] | None = None

    def _slot(self) -> int:
        return self.tick() // self.period

    def infrared(self) -> list[int]:
        slot = self._slot()
        if self._ir is None or self._ir[0] != slot:
            self._ir = (slot, self.sensors.infrared())
        return self._ir[1]

    def light(self) -> list[int]:
        slot = self._slot()
        if self._light is None or self._light[0] != slot:
            self._light = (slot, self.sensors.light())
        return self._light[1]


def _ints(args: list[str], n: int) -> list[int] | None:
    if len(args) != n:
        return None
    try:
        return [int(a) for a in args]
    except ValueError:
        return None


def answer(line: str, robot: SimRobot, cache: SensorCache) -> str | None:
    """The reply to one command line, or None for an empty line (no reply).

    Unknown commands answer ``z,Unknown command``; a known command with the wrong number
    or kind of arguments answers ``z,Protocol error``, as the robot does.
    """
    line = line.strip()
    if not line:
        return None
    parts = [p.strip() for p in line.split(",")]
    cmd, args = parts[0], parts[1:]
    if cmd == "B" and not args:
        return VERSION_REPLY
    if cmd == "D":
        v = _ints(args, 2)
        if v is None:
            return PROTOCOL_ERROR
        robot.set_speeds(*v)
        robot.speed_mode = True
        return "d"
    if cmd == "E" and not args:
        return f"e,{robot.left},{robot.right}"
    if cmd == "G":
        v = _ints(args, 2)
        if v is None:
            return PROTOCOL_ERROR
        robot.set_encoders(*v)
        return "g"
    if cmd == "H" and not args:
        left, right = robot.encoders()
        return f"h,{left},{right}"
    if cmd == "K" and not args:
        s = motion_status(robot)
        return "k," + ",".join(str(s[k]) for k in ("left_target", "left_mode", "left_error",
                                                    "right_target", "right_mode", "right_error"))
    if cmd == "L":
        v = _ints(args, 2)
        if v is None or v[0] not in (0, 1) or v[1] not in (0, 1, 2):
            return PROTOCOL_ERROR
        n, a = v
        robot.leds[n] = (not robot.leds[n]) if a == 2 else bool(a)
        return "l"
    if cmd == "N" and not args:
        return "n," + ",".join(map(str, cache.infrared()))
    if cmd == "O" and not args:
        return "o," + ",".join(map(str, cache.light()))
    if cmd in ("B", "E", "H", "K", "N", "O"):
        return PROTOCOL_ERROR  # a known command with arguments it does not take
    return UNKNOWN
