"""Scenario files that are wrong: each error names the line and column, and says what to do."""
from __future__ import annotations

import os

import pytest

from scarab.scenario import ScenarioError, case_of, load_scenario, make_case
from scarab.sim import WorldError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SQUARE = os.path.join(ROOT, "specs", "fsm_square.yaml")
EMPTY = os.path.join(ROOT, "worlds", "empty.yaml")
HEAD = f"spec: {SQUARE}\nworld: {EMPTY}\n"

CASES = [
    # (scenario text, line:col, message)
    (HEAD + "duraton: 30\nexpect:\n  - contacts: {max: 0}\n",
     "3:1", "unknown field 'duraton': did you mean 'duration'?"),
    (HEAD + "duration: 30\nexpect:\n  - contact: {max: 0}\n",
     "5:5", "unknown field 'contact' in expect[0]: did you mean 'contacts'?"),
    (HEAD + "duration: 30\nexpect:\n  - {contacts: {max: 0}, distance: {min: 3}}\n",
     "5:5", "expect[0]: an assertion needs exactly one of contacts, contact_time, distance, reach, near, signal, "
            "walls_mapped, wall_gaps, runtime_errors (got contacts, distance)"),
    (HEAD + "duration: 30 minutes\nexpect:\n  - contacts: {max: 0}\n",
     "3:11", "duration: '30 minutes' is not a duration: write seconds (600) or 600s, 10min, 500ms"),
    (HEAD + "duration: 30\nexpect:\n  - contacts: {}\n",
     "5:15", "expect[0].contacts: give min, max or both"),
    (HEAD + "duration: 30\nexpect:\n  - distance: {min: 5, max: 2}\n",
     "5:15", "expect[0].distance: min 5 is above max 2"),
    (HEAD + "duration: 30\nexpect:\n  - near: {at: 3}\n",
     "5:11", "missing field 'within' in expect[0].near"),
    (HEAD + "duration: 30\nexpect:\n  - near: {within: 3, at: 3, when: {signal: leg, becomes: 1}}\n",
     "5:11", "expect[0].near: give at (a time) or when (a signal's change), not both"),
    (HEAD + "duration: 30\nexpect:\n  - reach: {point: [3], within: 4}\n",
     "5:20", "expect[0].reach.point: item 1 is missing (a point is [x, y])"),
    (HEAD + "duration: 30\nexpect:\n  - signal: {name: leg, final: 1, ever: 2}\n",
     "5:13", "expect[0].signal: a signal check needs exactly one of final, ever, always, never, changes "
             "(got final, ever)"),
    (HEAD + "duration: 30\ninputs:\n  - {t: -1, input: x, value: 1}\nexpect:\n  - contacts: {max: 0}\n",
     "5:9", "inputs[0].t: Input should be greater than or equal to 0"),
    (HEAD + "duration: 30\nexpect: []\n",
     "4:9", "expect: List should have at least 1 item after validation, not 0"),
    (f"world: {EMPTY}\nduration: 30\nexpect:\n  - contacts: {{max: 0}}\n",
     "1:1", "a scenario needs exactly one of spec (a .yaml spec) or plan (a .plan.json)"),
    (HEAD + "duration: [30\n", "4:1", "invalid YAML: expected ',' or ']', but got '<stream end>'"),
    ("- 1\n", "1:1", "a scenario file must be a mapping (spec:, world:, duration:, expect:, ...)"),
]


@pytest.mark.parametrize("text, where, message", CASES)
def test_a_wrong_scenario_file_is_located(tmp_path, text, where, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(path))
    assert err.value.render().splitlines()[0] == f"{path}:{where}: error: {message}"


PLANNED = [
    # mistakes that need the plan to be seen: found when the scenario becomes a case
    ("duration: 30\nexpect:\n  - signal: {name: lge, final: Edge}\n",
     "5:20", "the plan has no signal 'lge': did you mean 'leg'?"),
    ("duration: 30\nexpect:\n  - signal: {name: leg, field: mdoe, final: Edge}\n",
     "5:32", "no field 'mdoe' in a value of type {mode: Tag, start: (Float, Float, Float)} (its fields: mode, start)"),
    ("duration: 30\nexpect:\n  - signal: {name: leg, field: [start, 3], final: 1}\n",
     "5:32", "field 3 does not fit a value of type {mode: Tag, start: (Float, Float, Float)}"),
    ("duration: 30\nexpect:\n  - signal: {name: leg, field: mode, final: 3}\n",
     "5:45", "leg.mode: expected a string, got 3"),
    ("duration: 30\nexpect:\n  - near: {within: 5, when: {signal: position, field: 2, becomes: up}}\n",
     "5:67", "position: expected a Float, got 'up'"),
    ("duration: 30\nexpect:\n  - walls_mapped: {min: 0.5}\n",
     "5:19", "the plan has no signal 'obstacles' (its signals: wheels_mm_last, wheels_mm_diff, position, leg)"),
    ("duration: 30\nexpect:\n  - walls_mapped: {min: 0.5, signal: position}\n",
     "5:19", "walls_mapped reads obstacle points: 'position' is a (Float, Float, Float), "
             "not a List (Float, Float) or Points"),
    ("duration: 30\nexpect:\n  - contacts: {max: 0}\n    robot: left\n",
     "6:12", "the spec has no robot 'left' (it drives one unnamed robot)"),
    ("duration: 30\ninputs:\n  - {t: 1, input: mouse.clik, value: [1, 2]}\nexpect:\n  - contacts: {max: 0}\n",
     "5:19", "the spec has no input 'mouse.clik' (its inputs: wheels_mm)"),
    ("duration: 30\ninputs:\n  - {t: 1, input: wheels_mm, value: {left: 1, right: 2}}\nexpect:\n"
     "  - contacts: {max: 0}\n",
     "5:5", "'wheels_mm' comes from the simulator: script the spec's own inputs or the host's (keys.*, mouse.click)"),
    ("duration: 30\ninputs:\n  - {t: 1, input: wheels_mm, value: {left: 1}}\nexpect:\n  - contacts: {max: 0}\n",
     "5:37", "input 'wheels_mm': expected an object with fields left, right, got {'left': 1}"),
    ("duration: 30\nstart: {x: 10}\nexpect:\n  - contacts: {max: 0}\n",
     "4:8", "robot robots[0] starts inside a wall (overlapping it by 27.0 mm)"),
    ("duration: 30\nparams: {edg: 3}\nexpect:\n  - contacts: {max: 0}\n", None, None),
]


@pytest.mark.parametrize("text, where, message", PLANNED)
def test_a_scenario_that_does_not_fit_its_plan_is_located(tmp_path, text, where, message):
    path = tmp_path / "s.yaml"
    path.write_text(HEAD + text)
    scenario = load_scenario(str(path))
    if where is None:  # a param the spec does not have: the compiler says so, as for --param
        from scarab.compiler import SpecError

        with pytest.raises(SpecError) as err:
            make_case(scenario)
        assert err.value.render().splitlines()[0] == "error: --param edg: no such param"
        return
    with pytest.raises(ScenarioError) as err:
        make_case(scenario)
    assert err.value.render().splitlines()[0] == f"{path}:{where}: error: {message}"


def test_files_a_scenario_names_are_relative_to_it_and_must_exist(tmp_path):
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "s.yaml"
    path.write_text("spec: nope.yaml\nworld: ../w.yaml\nduration: 3\nexpect:\n  - contacts: {max: 0}\n")
    with pytest.raises(ScenarioError) as err:
        make_case(load_scenario(str(path)))
    assert err.value.render().splitlines()[0] == f"{path}:1:7: error: no such file: {tmp_path}/sub/nope.yaml"
    path.write_text(f"spec: {SQUARE}\nworld: ../w.yaml\nduration: 3\nexpect:\n  - contacts: {{max: 0}}\n")
    (tmp_path / "w.yaml").write_text("name: w\narena: {width: 100, height: 100}\nrobots:\n  - start: {x: 50, y: 50, raduis_mm: 3}\n")
    with pytest.raises(WorldError) as err:  # the world's own error, located in the world file
        make_case(load_scenario(str(path)))
    assert err.value.render().splitlines()[0] == (f"{tmp_path}/sub/../w.yaml:4:27: error: unknown field "
                                                  "'raduis_mm' in robots[0].start")


def test_a_spec_without_a_robot_needs_no_world_and_one_with_a_robot_does(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(f"spec: {SQUARE}\nduration: 3\nexpect:\n  - signal: {{name: leg, field: mode, ever: Turn}}\n")
    with pytest.raises(ScenarioError) as err:
        make_case(load_scenario(str(path)))
    assert err.value.render().splitlines()[0] == (f"{path}:1:1: error: this spec drives a robot: give the scenario "
                                                  "a world (world: worlds/arena.yaml)")
    counter = os.path.join(ROOT, "specs", "click_counter.yaml")
    path.write_text(f"spec: {counter}\nduration: 3\nexpect:\n  - contacts: {{max: 0}}\n")
    with pytest.raises(ScenarioError) as err:
        make_case(load_scenario(str(path)))
    assert err.value.render().splitlines()[0] == (f"{path}:4:15: error: 'contacts' needs the simulator's ground "
                                                  "truth: give the scenario a world")


def test_a_case_built_in_python_reports_its_mistakes_without_a_file():
    with pytest.raises(ScenarioError) as err:
        case_of(SQUARE, EMPTY, 10, expect=[{"contacts": {"mx": 0}}])
    assert err.value.render() == "error: unknown field 'mx' in expect[0].contacts: did you mean 'max'?"
