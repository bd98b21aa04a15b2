"""The robot model: one description of the Khepera II, and one rounding of motor
commands for every backend."""
from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "data" / "khepera"))
from fakerobot import FakeRobot  # noqa: E402
from helpers import Driven  # noqa: E402

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource  # noqa: E402
from scarab.robots import DEFAULT, KHEPERA2, MODELS, OutputError, UnknownModel, get  # noqa: E402
from scarab.runtime.clock import VirtualClock  # noqa: E402
from scarab.sim import make_sim_sources, parse_world  # noqa: E402

NAN = float("nan")
SPEEDS = [2.5, -2.5, 127.4, 300, NAN]


def test_wheel_speed_rejects_non_numbers():
    wheel_speed = KHEPERA2.wheel_speed
    with pytest.raises(ValueError) as e:
        wheel_speed(float("nan"), 127)
    assert str(e.value) == "wheel speed must be a finite number, not nan"
    assert wheel_speed(-0.5, 127) == -1 and wheel_speed(1e9, 127) == 127


class _Bus:
    def __init__(self) -> None:
        self.clock = VirtualClock()
        self.warnings: list[str] = []

    def warn(self, source: str, message: str) -> None:
        self.warnings.append(message)


def simulator_wheels(values: list[float]) -> tuple[list[tuple[int, int]], list[str]]:
    """What the simulated robot's wheels run at after each ``motors`` value."""
    world = parse_world("arena: {width: 1000, height: 1000}\nrobots:\n  - start: {x: 500, y: 500}\n")
    (src,) = make_sim_sources(world)
    bus = _Bus()
    src.open(bus, frozenset())
    wheels = []
    for x in values:
        src.deliver(0.0, {"motors": {"left": x, "right": -x}})
        wheels.append((src.robot.left, src.robot.right))
    return wheels, bus.warnings


def driver_wheels(values: list[float]) -> tuple[list[tuple[int, int]], list[str]]:
    """What the last ``D`` command sent to a robot said after each ``motors`` value."""
    with FakeRobot("tcp") as robot:
        src = Driven(KheperaSource(RobotConfig(port=robot.url, poll_ms=0, connect_timeout_ms=0,
                                               silence_timeout_ms=5000)), ())
        robot.wait_for(lambda c: c == ["G,0,0"])
        wheels = []
        for x in values:
            sent = len(robot.commands())
            src.deliver(0.0, {"motors": {"left": x, "right": -x}})
            if not math.isfinite(x) or abs(x) < 200:  # 300 clamps to what 127.4 sent: no new D
                robot.wait_for(lambda c: len(c) > sent)
            last = [c for c in robot.commands() if c.startswith("D,")][-1]
            wheels.append(tuple(int(v) for v in last.split(",")[1:]))
        src.close("done")
    prefix = f"khepera:{robot.url}: "
    return wheels, [w.removeprefix(prefix) for w in src.bus.warnings]


def test_the_simulator_and_the_driver_round_and_clamp_motors_alike():
    sim, sim_warnings = simulator_wheels(SPEEDS)
    real, real_warnings = driver_wheels(SPEEDS)
    # expect: half away from zero (2.5 -> 3, not Python's 2), clamped to 127; NaN stops the robot
    assert sim == real == [(3, -3), (-3, 3), (127, -127), (127, -127), (0, 0)]
    assert sim_warnings == real_warnings == [
        "stopped the motors: motors value {'left': nan, 'right': nan}: "
        "wheel speed must be a finite number, not nan"]


def test_models_are_found_by_name():
    assert get() is get(DEFAULT) is KHEPERA2 and MODELS == {"khepera2": KHEPERA2}
    with pytest.raises(UnknownModel) as e:
        get("epuck")
    assert str(e.value) == "unknown robot model 'epuck' (known: khepera2)"


@pytest.mark.parametrize("value, message", [
    ({"left": 1}, "'right'"),
    (5, "'int' object is not subscriptable"),
    ({"left": 1, "right": "2"}, "wheel speed must be a finite number, not '2'"),
    ({"left": True, "right": 2}, "wheel speed must be a finite number, not True"),
])
def test_malformed_motors_say_why(value, message):
    with pytest.raises(OutputError) as e:
        KHEPERA2.motors(value)
    assert str(e.value) == message


def test_leds_are_one_state_per_led():
    assert KHEPERA2.led_states((1, 0)) == (True, False)
    for bad in ([True], (True, False, True), "on"):
        with pytest.raises(OutputError) as e:
            KHEPERA2.led_states(bad)
        assert str(e.value) == "expected (Bool, Bool)"


def test_robot_io_md_lists_the_models_inputs_and_outputs():
    text = (Path(__file__).resolve().parents[1] / "docs" / "robot-io.md").read_text()
    rows = {}  # name -> the first `code` of its type cell, in the tables' rows
    for line in text.splitlines():
        cells = line.split("|")[1:-1]
        if len(cells) == 3 and re.fullmatch(r" *`\w+` *", cells[0]):
            rows[cells[0].strip(" `")] = re.search(r"`([^`]*)`", cells[1]).group(1)
    # expect: every input with the type the compiler gives it, every output
    assert {k: rows.get(k) for k in KHEPERA2.input_types} == dict(KHEPERA2.input_types)
    assert {o.name: rows.get(o.name) for o in KHEPERA2.outputs} == {
        o.name: o.type for o in KHEPERA2.outputs}


def _imports(root: Path, package: str) -> dict[str, set[str]]:
    """Module -> the scarab modules it imports anywhere in its text (lazy imports too)."""
    import ast

    graph: dict[str, set[str]] = {}
    for path in sorted((root / package.replace(".", "/")).rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        name = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        base = name if rel.name == "__init__" else name.rsplit(".", 1)[0]
        deps = graph.setdefault(name, set())
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.startswith("scarab"))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = base.split(".")
                    target = ".".join(parts[:len(parts) - node.level + 1])
                    target = f"{target}.{node.module}" if node.module else target
                else:
                    target = node.module or ""
                if target.startswith("scarab"):
                    deps.add(target)
                    deps.update(f"{target}.{a.name}" for a in node.names)
    return graph


def test_robot_model_simulator_and_driver_have_no_import_cycle_and_respect_layers():
    root = Path(__file__).resolve().parents[1]
    graph: dict[str, set[str]] = {}
    for package in ("scarab.robots", "scarab.sim", "scarab.khepera"):
        graph.update(_imports(root, package))

    def is_module(name: str) -> bool:
        path = root / name.replace(".", "/")
        return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()

    for mod in graph:  # keep only edges to modules, not to the names they import
        graph[mod] = {d for d in graph[mod] if d != "scarab" and is_module(d)}
    # expect: the robot model needs only the error root; the driver never the simulator;
    # none of them the compiler or the command line
    assert {d for m, ds in graph.items() if m.startswith("scarab.robots") for d in ds
            if not d.startswith("scarab.robots")} == {"scarab.errors"}
    assert not [m for m, ds in graph.items() if m.startswith("scarab.khepera")
                for d in ds if d.startswith("scarab.sim")]
    assert not [d for ds in graph.values() for d in ds
                if d.startswith(("scarab.compiler", "scarab.cli"))]
    seen: dict[str, int] = {}

    def visit(mod: str, path: list[str]) -> None:
        seen[mod] = 1
        for dep in sorted(graph.get(mod, ())):
            assert seen.get(dep) != 1, f"import cycle: {' -> '.join(path + [dep])}"
            if dep not in seen:
                visit(dep, path + [dep])
        seen[mod] = 2

    for mod in sorted(graph):
        if mod not in seen:
            visit(mod, [mod])
