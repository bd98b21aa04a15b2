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
