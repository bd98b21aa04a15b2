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
