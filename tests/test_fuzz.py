"""Scarab's own fuzzer on fixed seeds: no mutant may crash, hang or be refused unlocated.

Each test runs a few thousand mutants (tests/fuzzing.py says which mutations and what
each must give) in well under the suite's time; ``bench/fuzz_campaign.py`` runs many
more, and docs/limits.md has its figures.
"""
from __future__ import annotations

import fuzzing


def test_mutated_specs_compile_and_run_or_are_refused_located():
    tally = fuzzing.Tally()
    fuzzing.fuzz_specs(seed=9, count=2500, tally=tally)
    # expect: no finding; and the mutants exercise both sides (most refused, some run)
    assert tally.findings == [], tally.report()
    assert tally.outcomes["spec: compiled"] > 50 and tally.outcomes["spec: refused"] > 2000


def test_mutated_async_robot_constant_host_and_module_input_specs():
    # the newer forms get mutants of their own: in the whole corpus they are a few among many
    corpus = fuzzing.newer_forms(fuzzing.shipped_specs() + fuzzing.test_specs())
    assert len(corpus) > 30 and {"manual.yaml", "half.yaml"} <= {n for n, _ in corpus}
    tally = fuzzing.Tally()
    fuzzing.fuzz_specs(seed=11, count=1000, tally=tally, corpus=corpus)
    assert tally.findings == [], tally.report()
    assert tally.outcomes["spec: compiled"] > 30 and tally.outcomes["spec: refused"] > 700


def _files(kind: str, maker, seed: int, count: int) -> fuzzing.Tally:
    tally = fuzzing.Tally()
    fuzzing.fuzz_files(seed, count, tally, kind, maker(tally))
    assert tally.findings == [], tally.report()
    return tally


def test_mutated_events_files_run_or_are_refused_with_where():
    tally = _files("events", fuzzing.events_maker, seed=4, count=1500)
    assert tally.outcomes["events: ran"] > 100 and tally.outcomes["events: refused"] > 500


def test_mutated_logs_replay_or_are_refused_with_where():
    tally = _files("log", fuzzing.log_maker, seed=5, count=1000)
    assert tally.outcomes["log: replayed"] > 100 and tally.outcomes["log: refused"] > 300


def test_mutated_and_edited_plans_run_or_are_refused():
    tally = _files("plan", fuzzing.plan_maker, seed=6, count=1000)
    assert tally.outcomes["plan: ran"] > 100 and tally.outcomes["plan: refused"] > 300
