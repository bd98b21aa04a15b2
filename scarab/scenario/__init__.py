"""Scenarios: a controller in a world with scripted inputs, run in lockstep and judged by assertions.

The Python API (docs/scenarios.md has the file format; ``scarab test`` runs files)::

    from scarab.scenario import load_scenario, make_case, run_case
    scenario = load_scenario("tests/scenarios/wanderer_maze.yaml")   # ScenarioError, located
    case = make_case(scenario, params={"near": 250}, seed=7)          # compiles; picklable
    result = run_case(case)                                           # deterministic
    result.passed, result.figures["distance_mm"], [o.text for o in result.outcomes]
"""
from .case import Case, case_of, compile_plan, make_case
from .checks import Outcome
from .format import Scenario, ScenarioError, load_scenario, parse_scenario
from .run import Result, figure_names, run_case, run_scenario

__all__ = ["Case", "Outcome", "Result", "Scenario", "ScenarioError", "case_of", "compile_plan", "figure_names", "load_scenario",
           "make_case", "parse_scenario", "run_case", "run_scenario"]
