"""World files: the shipped worlds load, and every error names its line and column."""
from pathlib import Path

import pytest

from scarab.sim import WorldError, load_world, parse_world

WORLDS = Path(__file__).resolve().parent.parent / "worlds"


def render(text: str) -> str:
    with pytest.raises(WorldError) as info:
        parse_world(text, "w.yaml")
    return info.value.render()


@pytest.mark.parametrize("name", ["empty", "arena", "maze", "rooms", "dead_end"])
def test_shipped_worlds_load(name):
    world = load_world(WORLDS / f"{name}.yaml")
    # expect: the file's name field matches its file name, and it has a robot
    assert world.name == name
    assert len(world.robots) >= 1


def test_maze_corridors_are_two_robot_widths():
    world = load_world(WORLDS / "maze.yaml")
    xs = sorted({p[0] for w in world.walls for p in w.segment})
    # expect: walls on a 150 mm grid, 10 mm thick: 140 mm between faces
    assert xs == [0, 150, 300, 450, 600, 750, 900]
    assert {w.thickness for w in world.walls} == {10}
    assert 150 - 10 == 2 * world.robots[0].radius_mm * 2


def test_unknown_field_points_at_the_key():
    text = "arena: {width: 1000, height: 1000}\nrobots:\n  - start: {x: 100, y: 100}\n    raduis_mm: 30\n"
    assert render(text) == (
        "w.yaml:4:5: error: unknown field 'raduis_mm' in robots[0]\n"
        "        raduis_mm: 30\n"
        "        ^")


def test_bad_number_points_at_the_value():
    text = "arena: {width: 1000, height: 1000}\nrobots:\n  - start: {x: 100, y: abc}\n"
    assert render(text) == (
        "w.yaml:3:24: error: robots[0].start.y: Input should be a valid number, "
        "unable to parse string as a number\n"
        "      - start: {x: 100, y: abc}\n"
        "                           ^")


def test_missing_field_points_at_the_mapping():
    text = "arena: {width: 1000}\nrobots:\n  - start: {x: 100, y: 100}\n"
    assert render(text) == (
        "w.yaml:1:8: error: missing field 'height' in arena\n"
        "    arena: {width: 1000}\n"
        "           ^")


def test_wall_with_two_kinds():
    text = ("arena: {width: 1000, height: 1000}\nwalls:\n  - segment: [[0, 0], [10, 10]]\n"
            "    box: {center: [120, 100], size: [40, 40]}\nrobots:\n  - start: {x: 500, y: 500}\n")
    assert render(text) == (
        "w.yaml:3:5: error: walls[0]: a wall needs exactly one of segment, polyline, polygon, box "
        "(got segment, box)\n"
        "      - segment: [[0, 0], [10, 10]]\n"
        "        ^")


def test_unknown_ir_model():
    text = "arena: {width: 1000, height: 1000}\nrobots:\n  - start: {x: 500, y: 500}\n    ir: {model: cubic}\n"
    assert render(text) == (
        "w.yaml:4:17: error: robots[0].ir.model: Input should be 'linear', 'exponential' or 'table'\n"
        "        ir: {model: cubic}\n"
        "                    ^")


def test_robot_inside_a_wall():
    text = ("arena: {width: 1000, height: 1000}\nwalls:\n  - box: {center: [120, 100], size: [40, 40]}\n"
            "robots:\n  - start: {x: 100, y: 100}\n")
    assert render(text) == (
        "w.yaml:5:12: error: robot robots[0] starts inside a wall (overlapping it by 35.0 mm)\n"
        "      - start: {x: 100, y: 100}\n"
        "               ^")


def test_overlapping_robots():
    text = ("arena: {width: 1000, height: 1000}\nrobots:\n  - {name: a, start: {x: 500, y: 500}}\n"
            "  - {name: b, start: {x: 550, y: 500}}\n")
    assert render(text) == (
        "w.yaml:4:22: error: robot 'b' overlaps robot 'a' at the start\n"
        "      - {name: b, start: {x: 550, y: 500}}\n"
        "                         ^")


def test_sensor_period_off_the_step_grid():
    text = "arena: {width: 1000, height: 1000}\nrobots:\n  - start: {x: 500, y: 500}\n    sensor_period_ms: 22\n"
    assert render(text) == (
        "w.yaml:4:23: error: sensor_period_ms 22 is not a whole number of physics steps "
        "(5 ms at 200 Hz)\n"
        "        sensor_period_ms: 22\n"
        "                          ^")


def test_yaml_syntax_error():
    text = "arena: {width: 1000, height: 1000\nrobots: []\n"
    assert render(text) == (
        "w.yaml:2:7: error: invalid YAML: expected ',' or '}', but got ':'\n"
        "    robots: []\n"
        "          ^")


def test_duplicate_robot_names():
    text = ("arena: {width: 1000, height: 1000}\nrobots:\n  - {name: a, start: {x: 200, y: 500}}\n"
            "  - {name: a, start: {x: 700, y: 500}}\n")
    assert render(text) == (
        "w.yaml:4:12: error: robot name 'a' is already used by robots[0]\n"
        "      - {name: a, start: {x: 700, y: 500}}\n"
        "               ^")


def test_missing_file_is_a_world_error(tmp_path):
    with pytest.raises(WorldError) as info:
        load_world(tmp_path / "nope.yaml")
    assert info.value.render() == f"error: cannot read world file {tmp_path / 'nope.yaml'}: No such file or directory"
