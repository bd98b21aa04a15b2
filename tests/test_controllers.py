"""The manual_control and with_manual_control modules (report 4.1): manual_control from wasd, with_manual_control toggled by space."""
from __future__ import annotations

import dataclasses
import os

from scarab.scenario import load_scenario, make_case, run_case

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

MANUAL = """
    name: m
    use: [{module: manual_control, params: {speed: 2}}]
    outputs:
      motors: manual_control
"""

WRAPPED = """
    name: w
    inputs: {auto_in: "{left: Int, right: Int}"}
    use: [{module: with_manual_control, params: {speed: 2}, inputs: {auto: auto_in}}]
    outputs:
      motors: with_manual_control
"""


def test_manual_control_is_the_reports_formula(run_spec):
    keys = [(x, y) for y in (1, 0, -1) for x in (-1, 0, 1)]
    out, _ = run_spec(MANUAL, [(i + 1, "keys.wasd", {"x": x, "y": y}) for i, (x, y) in enumerate(keys)])
    got = {keys[int(t) - 1]: (v["left"], v["right"]) for t, _, v in out if t >= 1}
    # left = speed x + speed y, right = -speed x + speed y: w with a turns about the left wheel
    assert got == {(-1, 1): (0, 4), (0, 1): (2, 2), (1, 1): (4, 0),
                   (-1, 0): (-2, 2), (0, 0): (0, 0), (1, 0): (2, -2),
                   (-1, -1): (-4, 0), (0, -1): (-2, -2), (1, -1): (0, -4)}


def test_space_presses_toggle_and_releases_do_not(run_spec):
    auto = {"left": 5, "right": 5}
    out, program = run_spec(WRAPPED, [
        (1, "auto_in", auto), (2, "keys.wasd", {"x": 0, "y": 1}),    # manual off: the keys do nothing
        (3, "keys.space", True), (4, "keys.space", False),          # on: the keys drive
        (5, "auto_in", {"left": 1, "right": 1}),                    # ignored while manual
        (6, "keys.space", True), (7, "keys.space", False)])         # off again
    assert [(t, v) for t, _, v in out if t >= 1] == [
        (1, auto), (2, auto), (3, {"left": 2, "right": 2}), (4, {"left": 2, "right": 2}),
        (5, {"left": 2, "right": 2}), (6, {"left": 1, "right": 1}), (7, {"left": 1, "right": 1})]
    assert program.value("manual_active") is False


def test_the_with_manual_scenario_fails_when_space_is_never_pressed():
    scenario = load_scenario(os.path.join(ROOT, "tests", "scenarios", "with_manual.yaml"))
    case = make_case(scenario)
    no_space = tuple(e for e in case.inputs if e[1] != "keys.space")
    result = run_case(dataclasses.replace(case, inputs=no_space))
    # expect: the wanderer kept driving through the 3 s the keys held it still
    assert not result.passed
    assert [o.key for o in result.outcomes if not o.passed] == ["near[1]", "near[2]", "manual_active.changes"]
