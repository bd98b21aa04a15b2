"""Every kind of user error, with the whole rendered message: location, source line, caret, hint."""
from __future__ import annotations

import pytest

from scarab.compiler import SpecError, compile_file


def message(spec_file, text: str, params=None) -> str:
    path = spec_file(text)
    with pytest.raises(SpecError) as info:
        compile_file(path, params)
    return info.value.render().replace(path, "spec.yaml")


def test_yaml_syntax_error(spec_file):
    assert message(spec_file, """
        name: bad
        signals:
          a: 1
         b: 2
    """) == (
        "spec.yaml:4:2: error: invalid YAML: did not find expected key\n"
        " 4 |  b: 2\n"
        "   |  ^\n"
        "  hint: check the indentation and quoting; expressions containing ': ' or starting with '{' need quotes")


def test_schema_unknown_field(spec_file):
    assert message(spec_file, """
        name: bad
        signal:
          a: 1
    """) == (
        "spec.yaml:2:1: error: unknown field 'signal'\n"
        " 2 | signal:\n"
        "   | ^^^^^^\n"
        "  hint: did you mean 'signals'?")


def test_schema_missing_field_in_a_form(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {x: Int}
        signals:
          total:
            fold: x
            step: total + x
        outputs: {total: total}
    """) == (
        "spec.yaml:5:5: error: missing field 'init'\n"
        " 5 |     fold: x\n"
        "   |     ^\n"
        "  hint: add 'init: ...'")


def test_expression_syntax_error(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {x: Int}
        outputs:
          y: x +* 2
    """) == (
        "spec.yaml:4:9: error: syntax error: unexpected '*'; expected an expression\n"
        " 4 |   y: x +* 2\n"
        "   |         ^")


def test_expression_syntax_error_inside_a_block_scalar(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {x: Int}
        outputs:
          y: |
            if x > 1
            then 2 else 3 +
    """) == (
        "spec.yaml:6:20: error: syntax error: the expression ends too early; expected an expression\n"
        " 6 |     then 2 else 3 +\n"
        "   |                    ^")


def test_unknown_name_with_did_you_mean(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {left: Int}
        outputs:
          motors: "{left: lfet, right: left}"
    """) == (
        "spec.yaml:4:19: error: unknown name 'lfet'\n"
        " 4 |   motors: \"{left: lfet, right: left}\"\n"
        "   |                   ^^^^\n"
        "  hint: did you mean 'left'?")


def test_type_mismatch_int_and_float(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {count: Int, ratio: Float}
        outputs:
          y: count + ratio
    """) == (
        "spec.yaml:4:6: error: type mismatch: both sides of '+' must have one type: Int and Float\n"
        " 4 |   y: count + ratio\n"
        "   |      ^^^^^^^^^^^^^\n"
        "  hint: Int and Float do not mix: convert with float(n), or round/floor/truncate(x)")


def test_type_mismatch_if_condition(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {n: Int}
        outputs:
          y: if n then 1 else 2
    """) == (
        "spec.yaml:4:9: error: type mismatch: the condition of 'if' must be Bool, but it is Int\n"
        " 4 |   y: if n then 1 else 2\n"
        "   |         ^")


def test_unknown_record_field(spec_file):
    assert message(spec_file, """
        name: bad
        outputs:
          y: wheels.middle
    """) == (
        "spec.yaml:3:6: error: this record has no field 'middle'\n"
        " 3 |   y: wheels.middle\n"
        "   |      ^^^^^^^^^^^^^\n"
        "  hint: its fields: left, right")


def test_cycle_is_listed_in_order(spec_file):
    assert message(spec_file, """
        name: bad
        inputs: {x: Int}
        signals:
          a: b + x
          b: c * 2
          c: a - 1
        outputs: {y: a}
    """) == (
        "spec.yaml:4:6: error: signals depend on each other in a cycle: a -> b -> c -> a\n"
        " 4 |   a: b + x\n"
        "   |      ^\n"
        "  note: 'a' reads 'b' at spec.yaml:4:6\n"
        "  note: 'b' reads 'c' at spec.yaml:5:6\n"
        "  note: 'c' reads 'a' at spec.yaml:6:6\n"
        "  hint: break the cycle with 'prev' (the previous value of a signal) or keep state in a 'fold'")


def test_a_fold_reading_itself_is_not_a_cycle(spec_file):
    plan = compile_file(spec_file("""
        name: ok
        inputs: {x: Int}
        signals:
          total: {fold: x, init: 0, step: total + x}
        outputs: {y: total}
    """))
    assert [n["name"] for n in plan.ir["nodes"]] == ["x", "total", "output:y"]


def test_recursion_is_rejected(spec_file):
    text = message(spec_file, """
        name: bad
        functions:
          f: \\n -> if n == 0 then 1 else n * f(n - 1)
        outputs: {y: f(3)}
    """)
    assert text.splitlines()[0] == "spec.yaml:3:38: error: functions call each other in a cycle: f -> f"
    assert text.splitlines()[-1] == "  hint: recursion is not allowed, so every tick terminates: use map, filter, fold or range"


def test_bad_param_override(spec_file):
    text = message(spec_file, """
        name: p
        params: {speed: 3}
        outputs: {y: speed}
    """, params={"sped": "4"})
    assert text == "error: --param sped: no such param\n  hint: did you mean 'speed'?"


def test_every_error_in_one_file_is_reported(spec_file):
    text = message(spec_file, """
        name: bad
        signals:
          a: 1 +
          b: )
    """)
    assert [ln.split(": error")[0] for ln in text.splitlines() if ": error" in ln] == ["spec.yaml:3:9", "spec.yaml:4:6"]


def test_compile_text_cleans_up_and_still_quotes_the_source(tmp_path):
    from scarab.compiler import compile_text

    plan = compile_text("name: t\ninputs: {x: Int}\noutputs: {y: x + 1}\n", base_dir=str(tmp_path))
    assert plan.instantiate().push("x", 1, 0.1) == (("y", 2),)
    with pytest.raises(SpecError) as info:
        compile_text("name: t\ninputs: {x: Int}\noutputs: {y: x + z}\n", base_dir=str(tmp_path))
    # expect: the temporary directory is gone, the message still shows the line
    assert list(tmp_path.iterdir()) == []
    text = info.value.render()
    assert text.endswith("spec.yaml:3:18: error: unknown name 'z'\n 3 | outputs: {y: x + z}\n   |                  ^")


def test_a_memory_bound_or_a_period_past_what_plans_hold_is_a_spec_error(spec_file):
    # expect: caught where it is written, not as an invalid plan when the run starts
    assert message(spec_file, """
        name: bad
        inputs: {x: Int}
        signals:
          late: {delay: x, by: 1s, max: 100000000}
        outputs: {y: late}
    """) == (
        "spec.yaml:4:33: error: 'max': input should be less than or equal to 10000000\n"
        " 4 |   late: {delay: x, by: 1s, max: 100000000}\n"
        "   |                                 ^^^^^^^^^")
    assert message(spec_file, """
        name: bad
        signals:
          tick: {every: 0.0000001}
        outputs: {y: tick}
    """) == (
        "spec.yaml:3:17: error: 'every' must be from 1e-06 to 1e+09 seconds, not 1e-07\n"
        " 3 |   tick: {every: 0.0000001}\n"
        "   |                 ^^^^^^^^^")
