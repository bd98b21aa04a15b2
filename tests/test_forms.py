"""Each signal form's firing rule (docs/semantics.md), one event at a time."""
from __future__ import annotations

from scarab.compiler import compile_file


def test_lift_fires_once_per_event_without_glitches(run_spec):
    # a diamond: both paths update before the join is computed, and it fires once
    out, _ = run_spec("""
        name: diamond
        inputs: {x: Int}
        signals:
          a: x + 1
          b: x * 2
          join: (a, b)
        outputs: {join: join}
    """, [(1, "x", 1), (2, "x", 5)])
    assert out == [(1.0, "join", (2, 2)), (2.0, "join", (6, 10))]


def test_merge_is_left_biased(run_spec):
    out, _ = run_spec("""
        name: merge
        inputs: {x: Int, y: Int}
        signals:
          double: x * 2
          m: {merge: [x, double, y]}
        outputs: {m: m}
    """, [(1, "x", 1), (2, "y", 7)])
    # expect: x and double fire together: the leftmost (x) wins
    assert out == [(1.0, "m", 1), (2.0, "m", 7)]


def test_keep_if_drop_repeats_count_prev(run_spec):
    out, _ = run_spec("""
        name: filters
        inputs: {x: Int}
        signals:
          positive: {keep_if: x, when: x > 0, init: 0}
          changed: {drop_repeats: x}
          n: {count: x}
          before: {prev: x, init: -1}
        outputs: {positive: positive, changed: changed, n: n, before: before}
    """, [(1, "x", 3), (2, "x", -2), (3, "x", -2), (4, "x", 5)])
    by = lambda name: [(t, v) for t, n, v in out if n == name]  # noqa: E731
    assert by("positive") == [(1.0, 3), (4.0, 5)]
    assert by("changed") == [(1.0, 3), (2.0, -2), (4.0, 5)]
    assert by("n") == [(1.0, 1), (2.0, 2), (3.0, 3), (4.0, 4)]
    assert by("before") == [(1.0, -1), (2.0, 3), (3.0, -2), (4.0, -2)]


def test_sample_fires_only_on_its_trigger(run_spec):
    out, _ = run_spec("""
        name: sample
        inputs: {pos: Int, click: Bool}
        signals:
          at_click: {sample: pos * 10, on: click}
        outputs: {s: at_click}
    """, [(1, "pos", 1), (2, "pos", 2), (3, "click", True), (4, "pos", 3)])
    assert out == [(3.0, "s", 20)]


def test_every_and_delay_are_exact_on_the_virtual_clock(run_spec):
    out, _ = run_spec("""
        name: timers
        inputs: {x: {type: Int, init: "0"}}
        signals:
          tick: {every: 250ms}
          later: {delay: x, by: 1s}
        outputs: {tick: tick, later: later}
    """, [(0.1, "x", 1), (0.3, "x", 2)], duration=1.6)
    assert [(t, v) for t, n, v in out if n == "tick"] == [(0.25, 0.25), (0.5, 0.5), (0.75, 0.75), (1.0, 1.0), (1.25, 1.25), (1.5, 1.5)]
    assert [(t, v) for t, n, v in out if n == "later"] == [(1.1, 1), (1.3, 2)]


def test_history_holds_the_values_of_the_window(run_spec):
    out, _ = run_spec("""
        name: hist
        inputs: {x: {type: Int, init: "0"}}
        signals:
          h: {history: x, over: 1s}
        outputs: {h: h}
    """, [(0.5, "x", 1), (1.0, "x", 2), (3.0, "x", 3)], duration=5)
    assert out == [(0.5, "h", [0, 1]), (1.0, "h", [0, 1, 2]), (1.5, "h", [1, 2]), (2.0, "h", [2]),
                   (3.0, "h", [2, 3]), (4.0, "h", [3])]


def test_runtime_error_keeps_the_last_value_and_is_reported(run_spec):
    out, program = run_spec("""
        name: div
        inputs: {d: {type: Float, init: "1.0"}}
        signals:
          ratio: 10.0 / d
        outputs: {ratio: ratio}
    """, [(1, "d", 2.0), (2, "d", 0.0), (3, "d", 4.0)])
    # expect: the division by zero fires nothing; the next good event goes on
    assert out == [(1.0, "ratio", 5.0), (3.0, "ratio", 2.5)]
    assert len(program.faults) == 1
    f = program.faults[0]
    assert (f.t, f.node, f.message) == (2.0, "ratio", "division by zero")
    assert f.location.endswith("spec.yaml:4:3")


def test_index_out_of_range_is_a_runtime_error(run_spec):
    out, program = run_spec("""
        name: idx
        inputs: {xs: List Int, i: Int}
        signals:
          pick: xs[i]
        outputs: {pick: pick}
    """, [(1, "xs", [4, 5]), (2, "i", 1), (3, "i", 7)])
    assert out == [(1.0, "pick", 4), (2.0, "pick", 5)]
    assert program.faults[-1].message == "index 7 is out of range for a list of 2"


def test_records_lists_lambdas_lets_and_maybe(run_spec):
    out, _ = run_spec("""
        name: language
        inputs: {xs: List Int}
        functions:
          sq: \\x -> x * x
        signals:
          r: |
            let s = sum(map(sq, xs)), big = filter(\\x -> x > 2, xs) in
            {total: s, big: big, first: head(big), n: len(xs), pairs: zip(xs, range(len(xs))),
             folded: fold(\\acc, x -> acc * 10 + x, 0, xs), slice: xs[1:], any_big: any(\\x -> x > 3, xs)}
          r2: "{r | total: r.total + 1}"
          fl: clamp(-1.0, 1.0, float(r2.total) / 10.0)
          angle: wrap_angle(3.0 * pi / 2.0)
        outputs: {r: r2, fl: fl, angle: angle, d: "with_default(-1, r.first)"}
    """, [(1, "xs", [1, 2, 3, 4])])
    got = {n: v for _, n, v in out}
    assert got["r"] == {"total": 31, "big": [3, 4], "first": got["r"]["first"], "n": 4,
                        "pairs": [(1, 0), (2, 1), (3, 2), (4, 3)], "folded": 1234, "slice": [2, 3, 4], "any_big": True}
    assert got["r"]["first"].value == 3
    assert got["fl"] == 1.0
    assert abs(got["angle"] + 3.141592653589793 / 2) < 1e-12
    assert got["d"] == 3


def test_int_literals_take_the_float_type_they_meet(run_spec):
    out, _ = run_spec("""
        name: lit
        inputs: {x: Float}
        outputs: {y: x * 2 + 1}
    """, [(1, "x", 0.5)])
    assert out == [(1.0, "y", 2.0)] and isinstance(out[0][2], float)


def test_same_spec_compiles_to_identical_bytes(spec_file):
    import glob

    for path in sorted(glob.glob("specs/*.yaml")):
        assert compile_file(path).to_json() == compile_file(path).to_json(), path


# ---- runtime errors on the generated fast path (codegen: inlined operations + explainers) ----
def test_a_failing_signal_does_not_fire_but_a_sibling_trigger_still_does(run_spec):
    out, program = run_spec("""
        name: siblings
        inputs: {xs: {type: List Int, init: "[0, 0]"}}
        signals:
          a: xs[0]
          b: xs[1]
          both: a + b
        outputs: {both: both}
    """, [(1, "xs", [1, 2]), (2, "xs", [5]), (3, "xs", []), (4, "xs", [10, 20])])
    # expect: at t=2 b fails and keeps 2, a fires: both = 5 + 2; at t=3 both fail: nothing fires
    assert out == [(1.0, "both", 3), (2.0, "both", 7), (4.0, "both", 30)]
    assert [(f.t, f.node, f.message) for f in program.faults] == [
        (2.0, "b", "index 1 is out of range for a list of 1"),
        (3.0, "a", "index 0 is out of range for a list of 0"),
        (3.0, "b", "index 1 is out of range for a list of 0"),
    ]
    assert program.faults[0].location.endswith("spec.yaml:5:3")


def test_a_fold_whose_step_fails_keeps_its_value_and_says_why_in_words(run_spec):
    out, program = run_spec("""
        name: roots
        inputs: {x: Float}
        signals:
          acc: {fold: x, init: "0.0", step: "acc + sqrt(x) + acc ^ 2 - acc * acc"}
          twice: acc * 2.0
        outputs: {twice: twice}
    """, [(1, "x", 4.0), (2, "x", -1.0), (3, "x", 9.0)])
    assert out == [(1.0, "twice", 4.0), (3.0, "twice", 10.0)]
    (f,) = program.faults
    # expect: the fast path's math.sqrt failed; the checked form names the number
    assert (f.t, f.node, f.message) == (2.0, "acc", "sqrt of a negative number (-1.0)")
    assert program.value("acc") == 5.0


def test_an_inlined_function_that_fails_is_explained_by_its_checked_twin(run_spec):
    out, program = run_spec("""
        name: third
        inputs: {xs: List Int}
        functions:
          third: \\ys -> ys[2]
        signals:
          big: {keep_if: xs, when: third(xs) > 0, init: "[]"}
          n: len(big)
        outputs: {n: n}
    """, [(1, "xs", [0, 0, 1]), (2, "xs", [1]), (3, "xs", [0, 0, 0]), (4, "xs", [1, 1, 1, 1])])
    # expect: keep_if fires only when its condition holds; a failing condition fires nothing
    assert out == [(1.0, "n", 3), (4.0, "n", 4)]
    assert [(f.t, f.node, f.message) for f in program.faults] == [
        (2.0, "big", "index 2 is out of range for a list of 1")]


def test_integer_division_modulo_and_powers_fail_as_the_checked_operators_do(run_spec):
    out, program = run_spec("""
        name: ops
        inputs: {a: Int, b: {type: Int, init: "1"}}
        signals:
          q: (a // b, a % b, (a + b) ^ 2, b ^ 3, 2 ^ b)
        outputs: {q: q}
    """, [(1, "a", 7), (2, "b", 2), (3, "b", 0), (4, "b", -1)])
    assert out == [(1.0, "q", (7, 0, 64, 1, 2)), (2.0, "q", (3, 1, 81, 8, 4))]
    assert [(f.t, f.message) for f in program.faults] == [
        (3.0, "integer division by zero"),
        (4.0, "an Int raised to a negative power (2^-1); use Floats"),
    ]


def test_a_failure_inside_a_call_s_first_argument_is_caught_at_init(run_spec):
    # min's first argument fails while the init pass runs (x starts at 0)
    out, program = run_spec("""
        name: first-arg
        inputs: {x: Int}
        outputs: {m: "min(3 % x, 9)"}
    """, [(1, "x", 2)])
    assert out == [(1.0, "m", 1)]
    assert [(f.t, f.node, f.message) for f in program.faults] == [(0.0, "output:m", "modulo by zero")]


def test_a_switch_over_stage_numbers_with_the_same_untils_moves_in_step(run_spec):
    out, _ = run_spec("""
        name: stages
        inputs: {key: Bool}
        signals:
          shown:
            switch:
              - {value: '"start"', until: key}
              - {value: '"running"', until: key}
              - {value: '"done"'}
          stage:
            switch:
              - {value: 0, until: key}
              - {value: 1, until: key}
              - {value: 2}
        outputs: {both: "(stage, shown)"}
    """, [(1, "key", True), (2, "key", True), (3, "key", False), (4, "key", True), (5, "key", False),
          (6, "key", True)])
    # expect: one long press (t=1,2) moves one stage; the next press (t=4) the next
    assert [v for _, _, v in out] == [(1, "running"), (1, "running"), (1, "running"), (2, "done"),
                                      (2, "done"), (2, "done")]
