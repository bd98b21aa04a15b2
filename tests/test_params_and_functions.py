"""Params may call functions, and functions read params: typed and computed in the order they need."""
from __future__ import annotations

import pytest

from scarab.compiler import SpecError, compile_file


def test_a_param_calls_a_function_that_reads_a_later_param(spec_file):
    program = compile_file(spec_file("""
        name: x
        functions:
          scaled: \\x -> x * gain + offset(x)
          offset: \\x -> x // 2 + base
        params:
          p: scaled(4)
          gain: 3
          base: 10
        outputs: {o: p}
    """)).instantiate()
    assert program.start(0.0) == [("o", 4 * 3 + 4 // 2 + 10)]


def test_a_param_that_reaches_itself_through_a_function_is_a_cycle(spec_file):
    path = spec_file("""
        name: x
        functions:
          f: \\x -> x + p
        params:
          p: f(1)
        outputs: {o: p}
    """)
    with pytest.raises(SpecError) as info:
        compile_file(path)
    assert info.value.render().replace(path, "spec.yaml") == (
        "spec.yaml:3:16: error: params and functions depend on each other in a cycle: f -> p -> f\n"
        " 3 |   f: \\x -> x + p\n"
        "   |                ^\n"
        "  note: 'f' reads 'p' at spec.yaml:3:16\n"
        "  note: 'p' reads 'f' at spec.yaml:5:6\n"
        "  hint: give the param a value that does not call the function")


def test_a_function_reading_several_fields_of_a_record_argument_types_on_a_list_of_records(run_spec):
    # the row of the argument's record is bound by its first field read; unifying it later
    # with the closed record of the list once crashed the compiler (a row bound to a record)
    outputs, _ = run_spec("""
        name: rows
        inputs:
          rs: "List {kind: Tag, a: Float, b: Float}"
        functions:
          f: \\c -> if c.kind == Lin then c.a else c.b
        outputs:
          o: map(\\c -> f(c), rs)
    """, [(1.0, "rs", [{"kind": "Lin", "a": 1.0, "b": 2.0}, {"kind": "Exp", "a": 3.0, "b": 4.0}])])
    assert outputs[-1] == (1.0, "o", [1.0, 4.0])
