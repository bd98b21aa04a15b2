"""Durations written with params (`every: update_interval`): worked out when the spec compiles."""
from __future__ import annotations


import pytest

from scarab.compiler import SpecError, compile_file
from scarab.runtime.clock import VirtualClock
from scarab.runtime.engine import Engine
from scarab.runtime.program import Program
from scarab.runtime.record import ScriptedSource

TICKS = """
    name: ticks
    params:
      period: 0.25
      half: period / 2
    signals:
      tick: {every: half}
      late: {delay: tick, by: 2 * period}
      recent: {history: tick, over: period + 0.25}
    outputs:
      t: tick
      l: late
      n: len(recent)
"""


def opts(plan) -> dict:
    return {n["name"]: n["opts"] for n in plan.ir["nodes"] if n.get("opts")}


def run(plan, duration: float) -> list:
    program = Program(plan.ir)
    clock, out = VirtualClock(), []
    engine = Engine(program, [ScriptedSource([], "test", program.inputs)], clock,
                    [lambda t, n, v: out.append((round(t, 9), n, v))])
    program.on_fault = engine.fault
    engine.run(duration)
    return out


def test_a_duration_of_params_is_a_number_in_the_plan_and_times_the_run(spec_file):
    plan = compile_file(spec_file(TICKS))
    assert opts(plan) == {"tick": {"every": 0.125}, "late": {"by": 0.5, "max": 10000},
                          "recent": {"over": 0.5, "max": 10000}}
    out = run(plan, 1.0)
    assert [t for t, n, _ in out if n == "t"] == [0.125 * k for k in range(1, 9)]
    # expect: each tick comes out of the delay 0.5 s later, and the history holds 0.5 s of
    # them: 4, and the one held when the window began
    assert [(t, v) for t, n, v in out if n == "l"] == [(0.125 * k + 0.5, 0.125 * k) for k in range(1, 5)]
    assert max(v for _, n, v in out if n == "n") == 5


def test_params_given_on_the_command_line_or_by_use_set_the_duration(spec_file, tmp_path):
    path = spec_file(TICKS)
    assert opts(compile_file(path, {"period": "1.0"}))["tick"] == {"every": 0.5}
    # expect: an Int param counts seconds too
    assert opts(compile_file(path, {"half": "2"}))["tick"] == {"every": 2.0}
    # expect: a module used twice, each use with its own period
    (tmp_path / "blink.yaml").write_text("name: blink\nparams: {period: 1.0}\nsignals:\n  on: {every: period}\n")
    user = spec_file("""
        name: two
        use:
          - {module: ./blink.yaml, as: fast, params: {period: 0.1}}
          - {module: ./blink.yaml, as: slow}
        outputs: {a: fast.on, b: slow.on}
    """, "two.yaml")
    assert opts(compile_file(user)) == {"fast.on": {"every": 0.1}, "slow.on": {"every": 1.0}}


@pytest.mark.parametrize("signal, message, column, hint", [
    ("{every: front}", "a duration cannot read the signal 'front'", 14,
     "it is worked out when the spec compiles: write seconds, or a param"),
    ("{every: n * axle}", "a duration is worked out when the spec compiles, from numbers, params and + - * /: "
     "not the robot constant 'axle' (known only when the robot is)", 18, "give it a param of its own, in seconds"),
    ('{every: "max(1.0, n)"}', "a duration is worked out when the spec compiles, from numbers, params and + - * /: "
     "not a call of 'max'", 15, "give it a param of its own, in seconds"),
    ("{every: n - 3}", "'every' must be a positive duration, not 0 s (n - 3)", 14,
     "a param in a duration counts seconds"),
    ("{every: n / (n - 3)}", "division by zero in a duration", 14, None),
    ("{every: n * 1e-9}", "'every' must be from 1e-06 to 1e+09 seconds, not 3e-09 (n * 1e-9)", 14,
     "a param in a duration counts seconds"),
    ('{every: "100 msec"}', "'every' must be a positive duration like 100ms, 3s or 2min, or a param, "
     "not '100 msec'", 14, None),
])
def test_a_duration_that_cannot_be_worked_out_says_where_and_why(spec_error, signal, message, column, hint):
    got = spec_error(f"""
        name: bad
        params: {{n: 3}}
        signals:
          front: max(infrared)
          t: {signal}
        outputs: {{o: t}}
    """)
    first = got.splitlines()
    assert first[0] == f"spec.yaml:5:{column}: error: {message}"
    assert (f"  hint: {hint}" in first) == (hint is not None)


def test_a_param_given_on_the_command_line_is_checked_where_the_duration_is(spec_file):
    path = spec_file(TICKS)
    with pytest.raises(SpecError) as info:
        compile_file(path, {"period": "-1.0"})
    text = info.value.render().replace(path, "spec.yaml")
    assert text.splitlines()[:6] == [
        "spec.yaml:6:17: error: 'every' must be a positive duration, not -0.5 s (half)",
        " 6 |   tick: {every: half}",
        "   |                 ^^^^",
        "  note: period = -1, from --param period",  # expect: where each value came from
        "  note: half = -0.5, as written at spec.yaml:4:9",
        "  hint: a param in a duration counts seconds"]
    assert "spec.yaml:7:27: error: 'by' must be a positive duration, not -2 s (2 * period)" in text


def test_a_param_given_by_use_is_named_where_it_was_given(spec_file, spec_error, tmp_path):
    (tmp_path / "blink.yaml").write_text("name: blink\nparams: {period: 1.0}\nsignals:\n  on: {every: period}\n")
    got = spec_error("""
        name: two
        use:
          - {module: ./blink.yaml, as: fast, params: {period: 0.0}}
        outputs: {a: fast.on}
    """).replace(str(tmp_path) + "/", "")
    assert got.splitlines()[0] == "blink.yaml:4:15: error: 'every' must be a positive duration, not 0 s (period)"
    assert "  note: fast.period = 0, given at spec.yaml:3:55" in got.splitlines()


def test_any_duration_text_compiles_to_a_number_in_bounds_or_is_a_located_error(spec_file):
    # property: whatever a duration says, the compiler gives a plan whose period is a
    # positive number in the form's bounds, or a SpecError located in the spec; never a traceback
    from hypothesis import given, settings
    from hypothesis import strategies as st

    seen = {"compiled": 0, "refused": 0}

    atoms = st.sampled_from(["period", "n", "front", "axle", "pi", "f(1.0)", "0", "2", "0.5", "1e-7", "1e12",
                             "100ms", "nope", "1" + "0" * 400])
    texts = st.recursive(atoms, lambda inner: st.one_of(
        st.tuples(inner, st.sampled_from(" + - * / ".split()), inner).map(lambda t: f"{t[0]} {t[1]} {t[2]}"),
        inner.map(lambda e: f"({e})"), inner.map(lambda e: f"-{e}")), max_leaves=5)

    @settings(max_examples=150, deadline=None, database=None)
    @given(texts)
    def check(text):
        path = spec_file(f"""
            name: prop
            params: {{period: 0.25, n: 3}}
            functions:
              f: \\x -> x
            signals:
              front: max(infrared)
              tick: {{every: {text!r}}}
            outputs: {{o: tick}}
        """)
        try:
            plan = compile_file(path)
        except SpecError as exc:
            assert all(d.span is not None and d.span.file == path for d in exc.diagnostics), exc.render()
            seen["refused"] += 1
            return
        period = opts(plan)["tick"]["every"]
        assert isinstance(period, float) and 1e-6 <= period <= 1e9
        seen["compiled"] += 1
    check()
    assert seen["compiled"] >= 10 and seen["refused"] >= 10, seen  # both ways were tried
