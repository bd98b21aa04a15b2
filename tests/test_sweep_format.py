"""Sweep files: lists and ranges expand as written, and every mistake is located (file:line:col) and explained."""
from __future__ import annotations

import os

import pytest

from scarab.errors import ScarabError
from scarab.scenario import figure_names, load_scenario, make_case, run_case
from scarab.sweep import load_sweep, parse_sweep, prepare

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ARENA_SCENARIO = os.path.join(ROOT, "tests", "scenarios", "wanderer_arena.yaml")
WANDERER = os.path.join(ROOT, "specs", "wanderer.yaml")
ARENA, ROOMS = (os.path.join(ROOT, "worlds", f"{w}.yaml") for w in ("arena", "rooms"))
S = f"scenario: {ARENA_SCENARIO}\n"
P = f"spec: {WANDERER}\nduration: 10\nworlds: [{ARENA}]\n"

CASES = [
    # (sweep text, line:col, the first line of the message)
    (S + "seed: 3\n", "2:1", "unknown field 'seed': did you mean 'seeds'?"),
    ("params: {near: [1]}\n", "1:1", "a sweep names exactly one of scenario (a scenario file) or spec (a spec or plan)"),
    (S + P, "1:1", "a sweep names exactly one of scenario (a scenario file) or spec (a spec or plan)"),
    (S + "expect:\n  - contacts: {max: 0}\n", "2:1", "a sweep of a scenario uses the scenario's assertions: leave "
     "out expect, or sweep its spec (spec:) with assertions of its own"),
    (f"spec: {WANDERER}\nworlds: [{ARENA}]\n", "1:1", "a sweep of a spec needs a duration (seconds, or 60s, 10min)"),
    (S + "duration: 3 minutes\n", "2:11", "duration: '3 minutes' is not a duration: write seconds (600) or 600s, "
     "10min, 500ms"),
    (S + "params:\n  near: {from: 1, to: 5, step: 0}\n", "3:32", "params.near.step: Input should be greater than 0"),
    (S + "params:\n  near: {from: 5, to: 1}\n", "3:9", "params.near: to 1 is below from 5"),
    (S + "params:\n  near: {from: 1, to: 5, stp: 1}\n", "3:26", "unknown field 'stp' in params.near"),
    (S + "params:\n  near: {from: 0, to: 1, step: 0.000001}\n", "3:9",
     "params.near: this range has 1000001 values, more than 100000: take a larger step"),
    (S + "params:\n  near: []\n", "3:9", "params.near: give at least one value"),
    (S + "params:\n  near: [100, 200, 100]\n", "3:20", "params.near: 100 is given twice"),
    (S + "seeds: 0\n", "2:8", "seeds: a count of seeds is at least 1, not 0"),
    (S + "seeds: [1, 2, 1]\n", "2:15", "seeds: 1 is given twice"),
    (S + "seeds: {from: 5, to: 1}\n", "2:8", "seeds: to 1 is below from 5"),
    (S + "params: {near: [1\n", "3:1", "invalid YAML: expected ',' or ']', but got '<stream end>'"),
    ("- 1\n", "1:1", "a sweep file must be a mapping (scenario: or spec:, params:, worlds:, seeds:, ...)"),
    # what needs the spec and the worlds: prepare
    (S + "params:\n  neer: [1, 2]\n", "3:3", "the spec has no param 'neer': did you mean 'near'?"),
    (S + "params:\n  near: [100, 2.5]\n", "3:15", "the spec does not compile with near=2.5:"),
    (S + "worlds: [nowhere.yaml]\n", "2:10", "no such world file: {dir}/nowhere.yaml"),
    (S + f"worlds: [{ARENA}, {ROOT}/tests/../worlds/arena.yaml]\n", f"2:{12 + len(ARENA)}",
     "worlds: two worlds are named 'arena' (a world is named by its file's name): rename one file"),
    (S + "figures: [distance]\n", "2:11", "no figure 'distance' in these runs: did you mean 'distance_mm'?"),
    (S + "figures: [contacts, contacts]\n", "2:21", "figures: 'contacts' is given twice"),
    ("scenario: nowhere.yaml\n", "1:11", "no such file: {dir}/nowhere.yaml"),
    (f"spec: {WANDERER}\nduration: 10\n", "1:1",
     "this spec drives a robot: give the sweep worlds to run in (worlds: [worlds/arena.yaml])"),
    (P + "expect:\n  - signal: {name: trun, final: Left}\n", "5:20", "the plan has no signal 'trun': did you mean 'turn'?"),
    (f"spec: {ROOT}/specs/two_wanderers.yaml\nduration: 10\nworlds: [{ARENA}]\n", "3:10",
     "the spec drives 2 robots but world 'arena' has 1"),
]


@pytest.mark.parametrize("text, where, message", CASES)
def test_a_wrong_sweep_file_is_located(tmp_path, text, where, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScarabError) as err:
        prepare(load_sweep(str(path)))
    assert err.value.render().splitlines()[0] == f"{path}:{where}: error: {message.format(dir=tmp_path)}"


def test_a_value_the_spec_does_not_take_quotes_the_sweep_then_the_spec(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(S + "params:\n  near: [100, x]\n")
    with pytest.raises(ScarabError) as err:
        prepare(load_sweep(str(path)))
    assert err.value.render().splitlines() == [
        f"{path}:3:15: error: the spec does not compile with near=x:",
        "      near: [100, x]",
        "                  ^",
        "  <--param near>:1:1: error: unknown name 'x'",
        "   1 | x",
        "     | ^",
    ]


def test_ranges_and_lists_expand_in_the_file_s_order():
    sweep = parse_sweep(S + "params:\n  near: {from: 20, to: 40, step: 5}\n  clear: [100, 120]\n"
                        "  side: {from: 0.1, to: 0.5, step: 0.1}\n  fast: 3\n")
    assert sweep.param_values() == {"near": [20, 25, 30, 35, 40], "clear": [100, 120],
                                    "side": [0.1, 0.2, 0.3, 0.4, 0.5], "fast": [3]}
    assert parse_sweep(S + "params:\n  near: {from: 1, to: 10, step: 4}\n").param_values() == {"near": [1, 5, 9]}
    assert parse_sweep(S + "seeds: 3\n").seed_values() == [1, 2, 3]
    assert parse_sweep(S + "seeds: {from: 7, to: 9}\n").seed_values() == [7, 8, 9]
    assert parse_sweep(S + "seeds: [5, 2]\n").seed_values() == [5, 2]
    assert parse_sweep(S).seed_values() is None


def test_prepare_lists_every_run_with_its_key_and_columns(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(S + f"params:\n  near: [200, 400]\n  side: [300, 350]\nworlds: [{ARENA}, {ROOMS}]\nseeds: 2\n"
                        "duration: 5\nfigures: [distance_mm, contacts]\n")
    plan = prepare(load_sweep(str(path)))
    assert plan.columns == ["key", "near", "side", "world", "seed", "status", "detail", "distance_mm", "contacts",
                            "digest"]
    assert len(plan.runs) == 2 * 2 * 2 * 2 == len({r.key for r in plan.runs}) == len({r.digest for r in plan.runs})
    assert [r.key for r in plan.runs[:5]] == [
        "near=200 side=300 world=arena seed=1", "near=200 side=300 world=arena seed=2",
        "near=200 side=300 world=rooms seed=1", "near=200 side=300 world=rooms seed=2",
        "near=200 side=350 world=arena seed=1"]
    assert plan.runs[5].cells == ("near=200 side=350 world=arena seed=2", "200", "350", "arena", "2")
    # one case per combination and world, shipped once; a run is an index and a seed
    assert len(plan.job.templates) == 4 * 2
    case = plan.job.templates[plan.runs[5].template]
    assert case.params == {"near": "200", "side": "350"} and case.duration == 5 and case.world.name == "arena"
    assert {n["name"]: n["expr"] for n in case.plan["params"]}["side"] == ["lit", 350]


def test_without_seeds_each_world_keeps_its_own(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(S + f"worlds: [{ARENA}, {ROOMS}]\n")
    plan = prepare(load_sweep(str(path)))
    assert [(r.key, r.seed) for r in plan.runs] == [("world=arena seed=2", 2), ("world=rooms seed=4", 4)]
    assert plan.job.figures == ("distance_mm", "contacts", "contact_time", "runtime_errors")


def test_figure_names_are_known_before_the_run(tmp_path):
    """The table's columns come from ``figure_names``: they are the keys the run gives, in its order."""
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"spec: {ROOT}/specs/fsm_square.yaml\nworld: {ROOT}/worlds/empty.yaml\nduration: 8\n"
                        "expect:\n  - reach: {point: [500, 560], within: 20}\n  - reach: {point: [0, 0], within: 5}\n"
                        "  - near: {within: 10}\n  - signal: {name: leg, field: mode, final: Edge}\n"
                        "  - signal: {name: leg, changes: {min: 1}}\n  - walls_mapped: {min: 0.5, signal: turned}\n")
    with pytest.raises(ScarabError):  # turned is not a list of points: the columns are never guessed
        figure_names(make_case(load_scenario(str(scenario))))
    scenario.write_text(scenario.read_text().replace("  - walls_mapped: {min: 0.5, signal: turned}\n", ""))
    case = make_case(load_scenario(str(scenario)))
    names = figure_names(case)
    assert names == list(run_case(case).figures)
    assert names[9:] == ["reach[0]_mm", "reach[0]_time", "reach[1]_mm", "reach[1]_time", "near", "leg.mode.final",
                         "leg.changes"]
    for f in sorted(os.listdir(os.path.join(ROOT, "tests", "scenarios"))):
        case = make_case(load_scenario(os.path.join(ROOT, "tests", "scenarios", f)), duration=3)
        assert figure_names(case) == list(run_case(case).figures), f
