"""The navigation module (report 3.8, 4.3.1-4.3.2): target, mesh, path off the tick, local navigation."""
from __future__ import annotations

import os

import pytest

from scarab.compiler import compile_file
from scarab.runtime.clock import VirtualClock
from scarab.runtime.engine import Engine
from scarab.runtime.executor import executor_for
from scarab.runtime.program import Program
from scarab.runtime.record import ScriptedSource
from scarab.scenario import load_scenario, make_case, run_case

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

NAV = """
    name: nav
    use: [navigation]
    outputs:
      motors: navigate
"""

STILL = {"left": 0.0, "right": 0.0}


@pytest.fixture
def run_nav(spec_file):
    """Run spec text on scripted events with its async signals computed (on the virtual clock)."""
    def run(text: str, events, duration: float, constants=None):
        program = Program(compile_file(spec_file(text)).ir, constants=constants)
        clock, outputs = VirtualClock(), []
        engine = Engine(program, [ScriptedSource(events, "test", program.inputs), executor_for(program, clock)],
                        clock, [lambda t, n, v: outputs.append((round(t, 9), n, v))])
        program.on_fault = engine.fault
        engine.run(duration)
        return outputs, program
    return run


def ticks(t0: float, t1: float, ir=(0,) * 8):
    """Sensor refreshes every 25 ms from t0 to t1: the robot stands still (odometry fires)."""
    n = round((t1 - t0) / 0.025)
    out = []
    for k in range(n + 1):
        t = round(t0 + k * 0.025, 6)
        out += [(t, "infrared", list(ir)), (t, "wheels_mm", STILL)]
    return out


def test_a_click_sets_the_target_and_enter_clears_it(run_nav):
    _, program = run_nav(NAV, [(1, "mouse.click", (100.0, 0.0))], duration=2)
    assert program.value("target").value == (100.0, 0.0)
    events = [(1, "mouse.click", (100.0, 0.0)), (2, "keys.enter", True), (3, "keys.enter", False)]
    _, program = run_nav(NAV, events, duration=3.5)
    assert program.value("target") is None  # the release does not bring it back
    _, program = run_nav(NAV, events + [(4, "mouse.click", (5.0, 6.0))], duration=4.5)
    assert program.value("target").value == (5.0, 6.0)


@pytest.mark.parametrize("target, action", [
    ((50.0, 0.0), "Forward"),          # straight ahead
    ((50.0, 15.0), "ForwardLeft"),     # 0.29 rad to the left: between perfect (0.15) and decent (0.6)
    ((50.0, -15.0), "ForwardRight"),
    ((0.0, 50.0), "SpinLeft"),         # a quarter turn to the left: more than decent
    ((-50.0, -1.0), "SpinRight"),
    ((10.0, 5.0), "Stop"),             # within arrive (15 mm): there
])
def test_local_navigation_chooses_the_action_by_the_angle(run_nav, target, action):
    events = ticks(0, 0.5) + [(0.5, "mouse.click", target)] + ticks(0.525, 1.0)
    out, program = run_nav(NAV, events, duration=1.0)
    assert program.value("action") == action
    speeds = {"Forward": (3, 3), "ForwardLeft": (3, 6), "ForwardRight": (6, 3), "SpinLeft": (-3, 3),
              "SpinRight": (3, -3), "Stop": (0, 0)}[action]
    assert (out[-1][2]["left"], out[-1][2]["right"]) == speeds
    # before the path came (100 ms after the click) it had nowhere to go
    assert [v for t, _, v in out if 0.5 <= t < 0.6] and all(v == {"left": 0, "right": 0}
                                                            for t, _, v in out if 0.5 <= t < 0.6)


@pytest.mark.parametrize("stop", [False, True])
def test_a_replan_keeps_the_old_path_or_stops_the_robot_as_asked(run_nav, stop):
    events = (ticks(0, 0.5) + [(0.5, "mouse.click", (50.0, 0.0))] + ticks(0.525, 1.0)
              + [(1.0, "mouse.click", (50.0, 1.0))] + ticks(1.025, 1.5))
    text = NAV.replace("use: [navigation]", f"use: [{{module: navigation, params: {{stop_while_planning: {stop}}}}}]")
    out, program = run_nav(text, events, duration=1.5)
    by_time = {t: v for t, _, v in out}
    # the second click asks for a plan; it comes 100 ms later, and the controller answers
    # every sensor refresh meanwhile: with the old path, or (the report's 4.3.3) standing still
    forward, still = {"left": 3, "right": 3}, {"left": 0, "right": 0}
    assert by_time[0.975] == forward
    assert by_time[1.05] == (still if stop else forward)
    assert by_time[1.15] == forward and program.value("action") == "Forward"


def test_the_path_is_replanned_when_walls_appear_at_most_once_per_interval(run_nav):
    # a wall at the robot's nose for 3 s: sensors 2 and 3 read 1000 at every refresh
    wall = (0, 0, 1000, 1000, 0, 0, 0, 0)
    events = ticks(0, 0.5) + [(0.5, "mouse.click", (300.0, 0.0))] + ticks(0.525, 4.0, wall)
    out, program = run_nav(NAV + "      p: planning\n", events, duration=4.0)
    requests = [t for t, n, v in out if n == "p" and v is True]
    # the click's request; the first look at the mesh (every update_interval, 1 s) sees the
    # wall's squares blocked and replans; later looks see no change
    assert requests == [0.5, 1.0]
    cost, cells = program.value("path").value
    assert not any(program.value("mesh").blocked(c) for c in cells[1:])


def test_without_replanning_the_navigator_hits_the_walls_it_did_not_know():
    case = make_case(load_scenario(os.path.join(ROOT, "tests", "scenarios", "navigator_maze.yaml")),
                     params={"update_interval": "1000"})
    result = run_case(case)
    # expect: its first path, planned on an empty map, runs into walls
    assert not result.passed
    assert result.figures["contacts"] >= 1
    assert result.figures["path.changes"] == 1


def test_the_navigator_reaches_the_target_with_the_reports_stop_while_planning_too():
    case = make_case(load_scenario(os.path.join(ROOT, "tests", "scenarios", "navigator_maze.yaml")),
                     params={"stop_while_planning": "True"})
    result = run_case(case)
    assert result.passed, result.summary()


def test_the_mesh_starts_from_the_map_file_and_the_first_plan_goes_round_its_walls(run_nav):
    # a wall across x = 100 mm from y = -200 to 200, as a map file would give it (--map, --mapro)
    wall = [[100.0, y * 5.0] for y in range(-40, 41)] * 4
    events = ticks(0, 0.5) + [(0.5, "mouse.click", (300.0, 0.0))] + ticks(0.525, 0.7)
    _, program = run_nav(NAV, events, duration=0.7, constants={"": {"saved_map": wall}})
    mesh = program.value("mesh")
    assert mesh.blocked(mesh.cell_of((100.0, 0.0)))
    _, cells = program.value("path").value
    # expect: the first plan already leaves the wall's squares out, round one of its ends
    assert not any(mesh.blocked(c) for c in cells)
    assert max(abs(j) for _, j in cells) * 30 > 200
