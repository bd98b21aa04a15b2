"""The wall-following explorers (report 4.2) and the wall_gaps figure that tells them apart."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from scarab.scenario import run_scenario
from scarab.scenario.walls import wall_gaps
from scarab.sim import World

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIOS = os.path.join(ROOT, "tests", "scenarios")
EXPLORER, EXPLORER2 = (os.path.join(ROOT, "specs", f"{n}.yaml") for n in ("explorer", "explorer2"))


def scenario(name: str) -> str:
    return os.path.join(SCENARIOS, name + ".yaml")


def test_the_explorers_pass_check_and_strict_lint():
    for command in ("check", "lint"):
        r = subprocess.run([sys.executable, "-m", "scarab", command, *(["--strict"] if command == "lint" else []),
                            EXPLORER, EXPLORER2], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout + r.stderr


def test_explorer2_follows_walls_with_fewer_gaps_than_explorer_and_never_touches_one():
    first = run_scenario(scenario("explorer_rooms"))
    second = run_scenario(scenario("explorer2_rooms"))
    assert first.passed and second.passed, first.summary() + "\n" + second.summary()
    assert second.figures["wall_gaps"] < first.figures["wall_gaps"]
    assert second.figures["contacts"] == 0 < first.figures["contacts"]


@pytest.mark.parametrize("name", ["explorer2_rooms", "explorer2_arena"])
def test_the_first_explorer_fails_the_second_ones_scenarios(name):
    result = run_scenario(scenario(name), spec=EXPLORER)
    assert not result.passed and result.figures["contacts"] > 0, result.summary()


def box_world() -> World:
    # a 100 x 100 box (a closed outline of 400 mm) and a 200 mm segment, in an arena without walls
    return World.model_validate({"name": "t", "arena": {"width": 1000, "height": 1000, "walls": False},
                                 "walls": [{"box": {"center": [200, 200], "size": [100, 100]}},
                                           {"segment": [[500, 500], [700, 500]], "thickness": 10}],
                                 "robots": [{"start": {"x": 800, "y": 800}}]})


def test_wall_gaps_are_holes_between_mapped_pieces_of_one_outline():
    world = box_world()
    # the box's bottom side (y = 150, x 150..250) mapped but for x 180..220; its other sides not at all
    bottom = [(x, 150.0) for x in range(150, 181, 5)] + [(x, 150.0) for x in range(220, 251, 5)]
    # the segment (pieces centred at 505, 515... 695) mapped up to 555 and at 645: a hole of 80 mm; the
    # rest, unmapped up to its end, is no gap
    segment = [(x, 505.0) for x in range(505, 556, 10)] + [(645.0, 505.0)]
    gaps = wall_gaps(world, bottom + segment, within=2.0, spacing=10.0, min_length=20.0)
    # the box: the bottom's pieces centred at 185, 195, 205 and 215 missed (40 mm), and round the outline
    # the 300 mm of its other three sides; then the segment's 80 mm
    assert sorted(gaps[:2]) == [40.0, 300.0] and gaps[2:] == [80.0]
    assert sorted(wall_gaps(world, bottom + segment, within=2.0, spacing=10.0, min_length=50.0)) == [80.0, 300.0]
    assert wall_gaps(world, [], within=2.0, spacing=10.0, min_length=20.0) == []  # nothing followed: no gap


def test_a_scenario_gives_the_controller_the_simulator_profiles_constants(tmp_path):
    # the simulator's IR fit (d = 50 - 0.05 r, up to 50 mm), as scarab run --sim gives it, not the real robot's
    (tmp_path / "spec.yaml").write_text("name: k\nsignals:\n  fit: \"(infrared[0], ir_calibration[0].kind, "
                                        "ir_calibration[0].a, ir_max_dist)\"\noutputs:\n  motors: '{left: 0, right: 0}'\n"
                                        "  o: fit\n")
    (tmp_path / "s.yaml").write_text(f"name: s\nspec: spec.yaml\nworld: {ROOT}/worlds/empty.yaml\nduration: 1\n"
                                     "expect:\n  - signal: {name: fit, final: [0, Lin, 50.0, 50.0]}\n")
    result = run_scenario(str(tmp_path / "s.yaml"))
    assert result.passed, result.summary()


def test_a_logs_default_signals_leave_out_the_accumulated_map(tmp_path):
    from scarab.compiler import compile_file
    from scarab.cli.runner import recorded_signals
    from scarab.runtime.watch import known_signals

    plan = compile_file(EXPLORER2).ir
    assert known_signals(plan) == ["position", "wheels_mm_diff", "obstacle_distances", "current_obstacles"]
    assert recorded_signals(plan, None) == known_signals(plan)
    assert recorded_signals(plan, "obstacles") == ["obstacles"]  # asked for, it is written
