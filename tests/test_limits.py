"""The limits of docs/limits.md hold: what is too large is refused at once with the limit
named, and a signal that grows too large is a runtime error with its location (issue 9,
items 11, 12 and 15)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from scarab import limits
from scarab.compiler import SpecError, compile_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def refused(path: str) -> str:
    with pytest.raises(SpecError) as info:
        compile_file(path)
    return info.value.render().replace(os.path.dirname(path) + os.sep, "")


def scarab(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120)


# ---- 11: reading ---------------------------------------------------------------------
def test_a_spec_past_the_size_limit_is_refused_where_it_passes_it(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("name: a\nsignals:\n" + "".join(f"  s{i}: {i}\n" for i in range(80_000)))
    text = refused(str(path))
    # expect: located at the first byte past the limit; nothing past it was read
    assert text.splitlines()[0] == ("big.yaml:63890:12: error: a spec and its modules may have at most "
                                    "1,000,000 bytes together")
    assert text.splitlines()[-1] == "  hint: docs/limits.md lists Scarab's limits"


def test_the_size_limit_counts_the_modules_too(tmp_path):
    (tmp_path / "m.yaml").write_text("name: m\nsignals:\n  s: 1\n" + "# padding\n" * 99_990)
    (tmp_path / "s.yaml").write_text("name: s\nuse: [m.yaml]\noutputs: {y: s}\n" + "# more\n" * 10)
    # expect: s.yaml's 108 bytes leave 999,892 to m.yaml: 24 of its head, 99,986 lines of 10, and 8 more
    assert refused(str(tmp_path / "s.yaml")).splitlines()[0] == (
        "m.yaml:99990:9: error: a spec and its modules may have at most 1,000,000 bytes together")


@pytest.mark.timeout(20)
def test_a_fifo_a_device_and_a_directory_are_refused_without_reading(tmp_path):
    fifo = tmp_path / "spec.yaml"
    os.mkfifo(fifo)  # nobody writes to it: opening it for reading the usual way blocks forever
    r = scarab("check", str(fifo), "/dev/zero", str(tmp_path))
    assert r.returncode == 1
    assert r.stderr == (
        f"error: cannot read {fifo}: it is a FIFO, not a file\n"
        "  hint: give the spec as a file; it is read whole before anything runs\n"
        "error: cannot read /dev/zero: it is a device, not a file\n"
        "  hint: give the spec as a file; it is read whole before anything runs\n"
        f"error: cannot read {tmp_path}: it is a directory, not a file\n"
        "  hint: give the spec as a file; it is read whole before anything runs\n"
        "3 of 3 specs failed\n")


def test_definitions_past_the_limit_are_refused_before_their_expressions_are_read(tmp_path):
    path = tmp_path / "many.yaml"
    path.write_text("name: a\nsignals:\n" + "".join(f"  s{i}: '{i} +'\n" for i in range(limits.DEFINITIONS + 1)))
    # expect: the 10,001st name, not 10,001 syntax errors
    assert refused(str(path)) == (
        "many.yaml:10003:3: error: a spec and its modules may define at most 10,000 signals, inputs, outputs, "
        "params and functions (each use of a module counts one more)\n"
        " 10003 |   s10000: '10000 +'\n"
        "       |   ^^^^^^\n"
        "  hint: docs/limits.md lists Scarab's limits")


def test_tokens_past_the_limit_are_refused_before_they_are_parsed(tmp_path):
    path = tmp_path / "long.yaml"
    path.write_text("name: a\noutputs:\n  y: \"[" + ",".join(["1"] * (limits.TOKENS // 2)) + "]\"\n")
    text = refused(str(path))
    assert text.splitlines()[0] == "long.yaml:3:6: error: a spec and its modules may have at most 200,000 tokens " \
                                   "in their expressions"


# ---- 12: growth at run time ------------------------------------------------------------
def _faults(run_spec, text: str, events):
    out, program = run_spec(text, events)
    return out, [(f.t, f.node, f.message) for f in program.faults]


def test_a_list_doubling_each_tick_stops_at_the_item_limit(run_spec):
    out, faults = _faults(run_spec, """
        name: grow
        inputs: {tick: Bool}
        signals:
          s: {fold: tick, init: [1], step: s ++ s}
        outputs: {n: len(s)}
    """, [(t, "tick", True) for t in range(1, 24)])
    # expect: 2^20 items would pass a million: the fold faults there, at each tick after, and
    # keeps its last value without firing
    assert out[-1] == (19.0, "n", 2 ** 19)
    assert faults == [(t, "s", "a list of 1,048,576 items is longer than the limit of 1,000,000")
                      for t in (20.0, 21.0, 22.0, 23.0)]


def test_a_string_doubling_each_tick_stops_at_the_item_limit(run_spec):
    _, faults = _faults(run_spec, """
        name: grow
        inputs: {tick: Bool}
        signals:
          s: {fold: tick, init: '"ab"', step: s ++ s}
        outputs: {n: s}
    """, [(t, "tick", True) for t in range(1, 21)])
    assert faults[0] == (19.0, "s", "a string of 1,048,576 characters is longer than the limit of 1,000,000")


def test_an_int_squared_each_tick_stops_at_the_digit_limit(run_spec):
    out, faults = _faults(run_spec, """
        name: grow
        inputs: {tick: Bool}
        signals:
          s: {fold: tick, init: 3, step: s * s}
        outputs: {s: s}
    """, [(t, "tick", True) for t in range(1, 16)])
    # 3^(2^13) has 3,909 digits; its square would have 7,818
    assert out[-1] == (13.0, "s", 3 ** 2 ** 13) and len(str(out[-1][2])) == 3909
    assert faults[0] == (14.0, "s", "an Int of about 10^7817 has more than 4,000 digits, the most an Int may have")


def test_sums_are_bounded_too(run_spec):
    _, faults = _faults(run_spec, f"""
        name: grow
        inputs: {{tick: Bool}}
        signals:
          s: {{fold: tick, init: {'9' * 3999}, step: s + s + 1}}
        outputs: {{s: s}}
    """, [(t, "tick", True) for t in range(1, 6)])
    # (10^3999 - 1) doubled four times is past 10^4000
    assert faults[0] == (4.0, "s", "an Int of about 10^4000 has more than 4,000 digits, the most an Int may have")


def test_nested_ranges_stop_at_the_work_of_one_tick(run_spec):
    out, faults = _faults(run_spec, """
        name: work
        inputs: {go: Int}
        outputs: {n: 'len(map(\\x -> len(range(go)), range(go)))', m: go}
    """, [(1, "go", 10), (2, "go", 1_000_000), (3, "go", 3)])
    assert faults == [(2.0, "output:n", "this tick goes through more than 10,000,000 list items "
                                        "(the most one tick may do)")]
    # expect: the tick's other outputs still run, and the next tick has its own work
    assert out == [(1.0, "m", 10), (1.0, "n", 10), (2.0, "m", 1_000_000), (3.0, "m", 3), (3.0, "n", 3)]


def test_appending_in_a_loop_counts_what_it_copies(run_spec):
    _, faults = _faults(run_spec, """
        name: work
        inputs: {go: Int}
        outputs: {n: 'len(fold(\\acc, x -> acc ++ [x], [], range(go)))'}
    """, [(1, "go", 100_000)])
    assert faults == [(1.0, "output:n", "this tick goes through more than 10,000,000 list items "
                                        "(the most one tick may do)")]


def test_a_failing_fast_form_is_explained_with_a_tick_of_its_own(run_spec):
    # the fast form uses 9 million items of the tick, then fails at the index: the checked
    # form that explains it would pass the tick's 10 million if it did not start its own
    _, faults = _faults(run_spec, """
        name: work
        inputs: {go: Int}
        outputs: {n: 'sum(map(\\i -> len(range(1000000)), range(9))) + [1][go]'}
    """, [(1, "go", 5)])
    assert faults == [(1.0, "output:n", "index 5 is out of range for a list of 1")]


def test_show_of_a_value_past_the_item_limit(run_spec):
    _, faults = _faults(run_spec, """
        name: text
        inputs: {n: Int}
        outputs: {t: 'show(range(n))'}
    """, [(1, "n", 100_000), (2, "n", 300_000)])
    assert faults == [(2.0, "output:t", "a string of 2,288,890 characters is longer than the limit of 1,000,000")]


# ---- 15: Ints at the edges ------------------------------------------------------------
def test_the_longest_int_is_printed_and_a_longer_one_is_a_runtime_error(tmp_path):
    spec = tmp_path / "big.yaml"
    spec.write_text("name: big\ninputs: {n: Int}\noutputs:\n  y: n ^ 3999\n  z: n ^ 4500\n  s: show(n ^ 4500)\n")
    events = tmp_path / "ev.jsonl"
    events.write_text('{"t": 1, "input": "n", "value": 10}\n')
    r = scarab("run", str(spec), "--inputs", str(events))
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in r.stdout.splitlines()]
    assert [x["signal"] for x in lines] == ["y"]
    assert r.stdout.splitlines()[-1] == '{"t": 1.0, "signal": "y", "value": 1' + "0" * 3999 + "}"
    # expect: located, in words, no traceback, no advice about sys.set_int_max_str_digits
    errors = [ln for ln in r.stderr.splitlines() if "runtime error in" in ln]
    assert errors == [
        f"{spec}:6:3: runtime error in 'output:s' at t=1.000s: 10^4500 has more than 4,000 digits, "
        "the most an Int may have",
        f"{spec}:5:3: runtime error in 'output:z' at t=1.000s: 10^4500 has more than 4,000 digits, "
        "the most an Int may have"]
    assert "Traceback" not in r.stderr and "set_int_max_str_digits" not in r.stderr


def test_every_limit_is_in_the_docs_with_its_value():
    with open(os.path.join(ROOT, "docs", "limits.md"), encoding="utf-8") as fh:
        text = fh.read()
    for name in dir(limits):
        if name.isupper():
            value = getattr(limits, name)
            # expect: the constant's name and its value as the docs write it (1,000,000)
            assert f"`{name}`" in text, name
            assert re.search(rf"`{name}`[^\n]*\b{value:,}\b", text), (name, value)
