"""Specs a hostile user would write (issue 9, items 1-10 and 23): each is refused with
the whole message, located, never with a traceback; what is valid runs."""
from __future__ import annotations

import os

import pytest

from scarab import limits
from scarab.compiler import SpecError, compile_file


def refused(path: str, params=None) -> str:
    with pytest.raises(SpecError) as info:
        compile_file(path, params)
    return info.value.render().replace(os.path.dirname(path) + os.sep, "")


def message(spec_file, text: str, params=None) -> str:
    return refused(spec_file(text), params)


def raw(tmp_path, data: bytes, name: str = "spec.yaml") -> str:
    path = tmp_path / name
    path.write_bytes(data)
    return str(path)


# ---- 1, 2: characters and encodings ---------------------------------------------------
def test_a_control_character_is_named_where_it_is(tmp_path):
    # expect: the character named, its line and column; the quoted line shows it as U+FFFD
    assert refused(raw(tmp_path, b"name: a\x0cb\n")) == (
        "spec.yaml:1:8: error: character U+000C (form feed) cannot be in a spec\n"
        " 1 | name: a\ufffdb\n"
        "   |        ^\n"
        "  hint: remove it; inside a string, write it as an escape such as \\n or \\t")
    assert refused(raw(tmp_path, b"name: a\noutputs:\n  y: \"\x00\"\n")).splitlines()[0] == (
        "spec.yaml:3:7: error: character U+0000 (NUL) cannot be in a spec")
    assert refused(raw(tmp_path, "name: a\n# \u0001\n".encode())).splitlines()[0] == (
        "spec.yaml:2:3: error: character U+0001 (a control character) cannot be in a spec")


def test_lines_are_counted_as_yaml_counts_them(tmp_path):
    # a form feed does not end a line (str.splitlines would say it does), a lone CR does
    text = refused(raw(tmp_path, b"name: a\rsignals:\r  s: 1 +\r"))
    assert text.splitlines()[:2] == [
        "spec.yaml:3:9: error: syntax error: the expression ends too early; expected an expression",
        " 3 |   s: 1 +"]


def test_a_spec_that_is_not_utf8_says_where(tmp_path):
    assert refused(raw(tmp_path, "name: caf\u00e9\n".encode("latin-1"))) == (
        "spec.yaml:1:10: error: this file is not UTF-8: byte 0xe9 cannot be read\n"
        " 1 | name: caf\ufffd\n"
        "   |          ^\n"
        "  hint: save it as UTF-8")
    assert refused(raw(tmp_path, "name: a\n".encode("utf-16"))).splitlines()[0] == (
        "spec.yaml:1:1: error: this file is UTF-16; Scarab reads UTF-8")
    # a module too
    raw(tmp_path, b"name: m\nsignals:\n  s: 1 # \xff\n", "m.yaml")
    assert refused(raw(tmp_path, b"name: a\nuse: [m.yaml]\noutputs: {y: s}\n")).splitlines()[0] == (
        "m.yaml:3:10: error: this file is not UTF-8: byte 0xff cannot be read")


def test_a_byte_order_mark_is_read_as_nothing(tmp_path):
    plan = compile_file(raw(tmp_path, "\ufeffname: a\noutputs: {y: 1}\n".encode()))
    assert plan.ir["spec"] == "a"


# ---- 3: literals -----------------------------------------------------------------------
def test_an_int_literal_past_the_limit(spec_file):
    big = "1" + "0" * limits.INT_DIGITS
    assert message(spec_file, f"name: a\noutputs:\n  y: x + {big}\ninputs: {{x: Int}}\n").splitlines()[0] == (
        "spec.yaml:3:10: error: an Int has at most 4,000 digits; this one has 4,001")
    # expect: a YAML scalar of more digits than Python reads (4,300) says the same
    text = message(spec_file, "name: a\noutputs:\n  y: " + "7" * 5000 + "\n")
    assert text.splitlines()[0] == "spec.yaml:3:6: error: an Int has at most 4,000 digits; this one has 5,000"
    assert text.splitlines()[-1] == "  hint: docs/limits.md lists Scarab's limits"
    # the longest Int is fine
    compile_file(spec_file("name: a\noutputs:\n  y: " + "9" * limits.INT_DIGITS + "\n"))


def test_a_float_literal_too_large(spec_file):
    assert message(spec_file, "name: a\noutputs:\n  o: 1e309\n") == (
        "spec.yaml:3:6: error: this number is too large for a Float (the largest is about 1.8e308)\n"
        " 3 |   o: 1e309\n"
        "   |      ^")
    # expect: an Int literal used as a Float, too large for one
    assert message(spec_file, "name: a\noutputs:\n  o: 1.0 * 1" + "0" * 309 + "\n").splitlines()[0] == (
        "spec.yaml:3:12: error: this number is too large for a Float (the largest is about 1.8e308)")
    # a YAML float that is infinite
    assert message(spec_file, "name: a\noutputs:\n  o: 1.0e+999\n").splitlines()[0] == (
        "spec.yaml:3:6: error: a Float in a spec must be a finite number, at most about 1.8e308")


def test_lint_and_run_take_a_huge_motor_value(spec_file):
    plan = compile_file(spec_file("name: a\noutputs:\n  motors: \"{left: 1" + "0" * 400 + ", right: 0}\"\n"))
    assert [w.message for w in plan.warnings] == [
        "motors.left can be more than 1e+308, outside the robot's range of -127..127"]


@pytest.mark.timeout(10)  # a hang, not a time: 2^24 looks at the params without the memo
def test_lint_bounds_of_params_used_twice_are_looked_at_once(spec_file):
    # each param squares the one before: its bounds are looked at once each
    params = "".join(f"  p{i + 1}: p{i} * p{i}\n" for i in range(24))
    plan = compile_file(spec_file(f"name: a\nparams:\n  p0: 2.0\n{params}outputs:\n"
                                  "  motors: \"{left: p24, right: 0.0}\"\n"))
    assert [w.message for w in plan.warnings] == [
        "motors.left can be more than 1e+308, outside the robot's range of -127..127"]


# ---- 4: depth --------------------------------------------------------------------------
@pytest.mark.parametrize("expr, col", [  # the caret: the leftmost place 65 levels deep
    (" + ".join(["1"] * 65), 7),
    (" and ".join(["True"] * 65), 7),
    ("[" * 64 + "1" + "]" * 64, 71),
    ("-(" * 64 + "1" + ")" * 64, 135),
    ("".join(f"let x{i} = 1 in " for i in range(64)) + "1", 952),  # the value bound by the 64th let
    (" ++ ".join(['"a"'] * 65), 7),
])
def test_an_expression_past_the_nesting_limit(spec_file, expr, col):
    text = message(spec_file, f"name: a\noutputs:\n  y: '{expr}'\n")
    assert text.splitlines()[0] == f"spec.yaml:3:{col}: error: this expression nests more than 64 levels deep"
    assert text.splitlines()[-1] == ("  hint: name parts of it as signals or functions; a long sum can be "
                                     "sum([a, b, ...])")


def test_a_long_sum_as_a_list_has_no_such_limit(run_spec):
    terms = ", ".join(["x"] * 2000)
    out, _ = run_spec(f"name: a\ninputs: {{x: Int}}\noutputs:\n  y: 'sum([{terms}])'\n", [(1, "x", 2)])
    assert out == [(1.0, "y", 4000)]


def test_yaml_nesting_past_the_limit(spec_file):
    flow = "[" * 65 + "1" + "]" * 65
    assert message(spec_file, f"name: a\nparams:\n  p: {flow}\n").splitlines()[0] == (
        "spec.yaml:3:68: error: mappings and lists nest more than 64 levels deep here")  # the 63rd [ is level 65
    block = "".join(" " * (2 * i + 2) + "-\n" for i in range(70))
    assert message(spec_file, f"name: a\nparams:\n  p:\n{block}").splitlines()[0] == (
        "spec.yaml:66:127: error: mappings and lists nest more than 64 levels deep here")
    # expect: YAML records and lists count towards an expression's nesting
    nested = "{a: " * 40 + "'" + " + ".join(["1"] * 30) + "'" + "}" * 40
    assert message(spec_file, f"name: a\noutputs:\n  y: {nested}\n").splitlines()[0].endswith(
        "error: this expression nests more than 64 levels deep")


def test_an_alias_inside_its_own_node(spec_file):
    assert message(spec_file, "name: a\nparams:\n  s: &a [*a]\n") == (
        "spec.yaml:3:10: error: the alias *a is inside the node it names\n"
        " 3 |   s: &a [*a]\n"
        "   |          ^\n"
        "  hint: a value cannot contain itself")


def test_an_alias_bomb_stops_at_the_node_limit(spec_file):
    bomb = "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
        f"  a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9))
    text = message(spec_file, f"name: a\nparams:\n  {bomb}")
    assert text.splitlines()[0].endswith(
        "error: this spec has more than 100,000 YAML nodes (aliases count their whole value)")
    assert text.splitlines()[-1] == "  hint: use params and functions to share values"


def test_aliases_within_the_limit_are_values(run_spec):
    out, _ = run_spec("name: a\nparams:\n  p: &v [1, 2]\n  q: *v\noutputs:\n  y: p ++ q\n", [])
    assert out == [(0.0, "y", [1, 2, 1, 2])]


# ---- 5, 6: tags, escapes ---------------------------------------------------------------
@pytest.mark.parametrize("value, tag", [("!foo a", "!foo"), ("!!int x", "!!int"), ("!!timestamp", "!!timestamp"),
                                        ("!!binary aGk=", "!!binary")])
def test_a_yaml_tag_is_refused(spec_file, value, tag):
    assert message(spec_file, f"name: a\noutputs:\n  y: {value}\n") == (
        f"spec.yaml:3:6: error: YAML tag '{tag}' has no meaning in a spec\n"
        f" 3 |   y: {value}\n"
        "   |      ^\n"
        "  hint: remove the tag; quote a value to make it text")


def test_a_date_is_an_expression_not_a_timestamp(run_spec):
    out, _ = run_spec("name: a\noutputs:\n  y: 2001-13-45\n", [])
    assert out == [(0.0, "y", 2001 - 13 - 45)]


def test_a_bad_escape_in_a_string(spec_file):
    assert message(spec_file, "name: a\noutputs:\n  o: '\"ab\\x\"'\n") == (
        "spec.yaml:3:10: error: syntax error: unknown escape '\\x' in a string\n"
        " 3 |   o: '\"ab\\x\"'\n"
        "   |          ^\n"
        "  hint: a string's escapes are \\\" \\\\ \\n \\t \\r and \\uXXXX")
    assert message(spec_file, "name: a\noutputs:\n  o: '\"\\ud800\"'\n").splitlines()[0] == (
        "spec.yaml:3:8: error: syntax error: unknown escape '\\ud800' in a string")


def test_the_escapes_a_string_has(run_spec):
    out, _ = run_spec("name: a\noutputs:\n  o: '\"a\\\"\\\\\\n\\t\\r\\u00e9\"'\n", [])
    assert out == [(0.0, "o", 'a"\\\n\t\r\u00e9')]


# ---- 7: modules ------------------------------------------------------------------------
def test_a_cycle_of_modules_is_listed_wherever_it_is_entered(spec_file):
    spec_file("name: mod_b\nuse: [mod_a.yaml]\nsignals:\n  b: 1\n", "mod_b.yaml")
    mod_a = spec_file("name: mod_a\nuse: [mod_b.yaml]\nsignals:\n  a: b + 1\n", "mod_a.yaml")
    spec = spec_file("name: spec\nuse: [mod_b.yaml]\noutputs:\n  y: b\n")
    want = (
        "mod_a.yaml:2:7: error: modules use each other in a cycle: mod_a.yaml -> mod_b.yaml -> mod_a.yaml\n"
        " 2 | use: [mod_b.yaml]\n"
        "   |       ^^^^^^^^^^\n"
        "  note: 'mod_a.yaml' uses 'mod_b.yaml' at mod_a.yaml:2:7\n"
        "  note: 'mod_b.yaml' uses 'mod_a.yaml' at mod_b.yaml:2:7\n"
        "  hint: move what they share into a module of its own that both use")
    assert refused(spec) == want
    assert refused(mod_a) == want


def test_a_module_that_is_a_directory(spec_file, tmp_path):
    (tmp_path / "lib.yaml").mkdir()
    assert message(spec_file, "name: s\nuse: [lib.yaml]\noutputs: {y: 1}\n") == (
        "spec.yaml:2:7: error: module 'lib.yaml' is a directory, not a file (lib.yaml)\n"
        " 2 | use: [lib.yaml]\n"
        "   |       ^^^^^^^^\n"
        "  hint: name the module's .yaml file")


def test_modules_nested_past_the_limit(spec_file):
    for i in range(40):
        spec_file(f"name: m{i}\nuse: [m{i + 1}.yaml]\n", f"m{i}.yaml")
    spec_file("name: m40\n", "m40.yaml")
    text = message(spec_file, "name: s\nuse: [m0.yaml]\noutputs: {y: 1}\n")
    assert text.splitlines()[0] == "m30.yaml:2:7: error: modules use modules more than 32 levels deep"


def test_module_instances_count_as_definitions(spec_file):
    # each module uses the next twice with different params: 2^20 instances if nothing stops it
    for i in range(20):
        spec_file(f"name: m{i}\nparams: {{k: 0}}\nuse:\n  - {{module: m{i + 1}.yaml, as: a, params: {{k: 1}}}}\n"
                  f"  - {{module: m{i + 1}.yaml, as: b, params: {{k: 2}}}}\n", f"m{i}.yaml")
    spec_file("name: m20\nparams: {k: 0}\n", "m20.yaml")
    text = message(spec_file, "name: s\nuse: [m0.yaml]\noutputs: {y: 1}\n")
    assert "error: a spec and its modules may define at most 10,000 signals, inputs, outputs, params and " \
           "functions (each use of a module counts one more)" in text.splitlines()[0]


# ---- 8, 9: check catches what run would refuse ------------------------------------------
def test_a_param_that_cannot_be_computed_is_a_spec_error(spec_file):
    assert message(spec_file, "name: p\nparams: {n: pi/0, m: 2}\noutputs: {y: n}\n") == (
        "spec.yaml:2:13: error: param 'n' cannot be computed: division by zero\n"
        " 2 | params: {n: pi/0, m: 2}\n"
        "   |             ^^^^\n"
        "  hint: params are computed once, before the run starts")


def test_a_param_override_that_cannot_be_computed(spec_file):
    path = spec_file("name: p\nparams: {n: 1}\noutputs: {y: n}\n")
    assert refused(path, {"n": "[1][5]"}) == (
        "<--param n>:1:1: error: param 'n' cannot be computed: index 5 is out of range for a list of 1\n"
        " 1 | [1][5]\n"
        "   | ^^^^^^\n"
        "  hint: params are computed once, before the run starts")


def test_params_and_functions_are_ordered_together(run_spec):
    # a param calling a function that reads another param (a KeyError in the plan before)
    out, _ = run_spec("name: p\nfunctions:\n  f: '\\x -> x * k'\nparams:\n  a: f(3)\n  k: 2\noutputs: {y: a}\n", [])
    assert out == [(0.0, "y", 6)]


def test_a_param_and_a_function_in_a_cycle(spec_file):
    assert message(spec_file, "name: p\nfunctions:\n  f: '\\x -> x + p'\nparams:\n  p: f(3)\noutputs: {o: p}\n") == (
        "spec.yaml:3:17: error: params and functions depend on each other in a cycle: f -> p -> f\n"
        " 3 |   f: '\\x -> x + p'\n"
        "   |                 ^\n"
        "  note: 'f' reads 'p' at spec.yaml:3:17\n"
        "  note: 'p' reads 'f' at spec.yaml:5:6\n"
        "  hint: give the param a value that does not call the function")


# ---- 10: the generated code has no limit of its own below the language's ---------------------
def _nest(fmt: str, n: int, core: str = "x") -> str:
    e = core
    for i in range(n):
        e = fmt.format(e=e, i=i)
    return e


DEEP = {  # each construct nested as deep as the language allows
    "sum": lambda n: " + ".join(["x"] * (n + 1)),
    "float sum": lambda n: " + ".join(["f"] * (n + 1)),
    "product": lambda n: " * ".join(["x"] * (n + 1)),
    "and": lambda n: " and ".join(["b"] * (n + 1)),
    "append": lambda n: " ++ ".join(["s"] * (n + 1)),
    "right sum": lambda n: _nest("(1 + {e})", n),
    "minus": lambda n: _nest("-({e})", n),
    "list": lambda n: _nest("[{e}]", n),
    "tuple": lambda n: _nest("({e}, 1)", n),
    "record": lambda n: _nest("{{a: {e}}}", n),
    "field": lambda n: _nest("{{a: {e}}}.a", n // 2),
    "update": lambda n: _nest("{{{e} | a: 1}}", n, "{a: 1}"),
    "index": lambda n: _nest("[{e}][0]", n // 2),
    "tuple index": lambda n: _nest("({e}, 1)[0]", n // 2),
    "slice": lambda n: _nest("{e}[0:1]", n, "[x]"),
    "if then": lambda n: _nest("if b then {e} else x", n),
    "else if": lambda n: _nest("if b then x else {e}", n),
    "if condition": lambda n: _nest("if {e} then b else b", n, "b"),
    "let body": lambda n: _nest("let y{i} = x in {e}", n),
    "let binding": lambda n: _nest("let y{i} = {e} in y{i}", n),
    "let tuple": lambda n: _nest("let (y{i}, w{i}) = ({e}, 1) in y{i}", n // 2),
    "lambda": lambda n: _nest("(\\y{i} -> {e})(x)", n // 2),
    "lambda tuple": lambda n: _nest("(\\(y{i}, w{i}) -> {e})((x, x))", n // 3),
    "max": lambda n: _nest("max({e}, x)", n),
    "sqrt": lambda n: _nest("sqrt({e})", n, "f"),
    "divide": lambda n: _nest("({e} / 2.0)", n, "f"),
    "square": lambda n: _nest("({e} ^ 2)", n, "f"),
    "int square": lambda n: _nest("({e} ^ 2)", n, "1"),
    "map": lambda n: _nest("map(\\z{i} -> z{i}, {e})", n // 2, "[x]"),
    "fold": lambda n: _nest("fold(\\a{i}, z{i} -> a{i} + z{i}, {e}, [x])", n // 2),
    "modulo": lambda n: _nest("({e} % 7)", n),
    "just": lambda n: _nest("with_default(0, Just({e}))", n // 2),
    "user function": lambda n: _nest("h({e})", n),
    "mixed": lambda n: _nest("(let q{i} = [max({e}, 1) + 1][0] in if b then q{i} else -q{i})", n // 5),
}


@pytest.mark.parametrize("name", sorted(DEEP))
def test_every_construct_nested_to_the_limit_compiles_and_runs(spec_file, name):
    n = limits.EXPR_DEPTH - 3  # room for the function's lambda and the call around it
    e = DEEP[name](n)
    # an async signal's result is plain data: not a record
    computed = "" if name in ("record", "update") else f"  a: {{async: '{e}', on: x}}\n"
    # and in a module whose inputs the use: entry binds
    spec_file("name: m\ninputs: {x: Int, f: Float, b: Bool, s: String}\nfunctions:\n  h: '\\v -> v'\n"
              f"signals:\n  out: '{e}'\n", name="m.yaml")
    plan = compile_file(spec_file(
        "name: t\ninputs: {x: Int, f: Float, b: Bool, s: String}\n"
        "use: [{module: m.yaml, as: m, inputs: {x: x + 1, f: f, b: b, s: s}}]\n"
        "functions:\n  h: '\\v -> v'\n"
        f"  g: '\\x, f, b, s -> {e}'\n"
        f"signals:\n  z: '{e}'\n  w: {{fold: x, init: '{e}', step: '{e}'}}\n{computed}"
        "outputs: {o: 'g(x, f, b, s)', z: z, w: w, i: m.out}\n"))
    program = plan.instantiate()
    program.push("x", 1, 0.1)
    assert program.faults == []
    if computed:  # the computation itself, as an executor runs it
        state = program.S[program.asyncs["a"]]
        state.compute(*state.args)


def test_the_deepest_expression_is_refused_one_level_deeper(spec_file):
    ok = " + ".join(["1"] * limits.EXPR_DEPTH)
    compile_file(spec_file(f"name: t\noutputs: {{y: '{ok}'}}\n"))
    assert "nests more than 64 levels" in message(spec_file, f"name: t\noutputs: {{y: '{ok} + 1'}}\n")


# ---- 23: types in messages -------------------------------------------------------------
def test_type_variables_print_as_their_kind_and_a_misspelt_field_is_guessed(spec_file):
    assert message(spec_file, """
        name: t
        inputs: {go: Bool}
        outputs:
          motors: "if go then {left: 1, right: 2} else {left: 1, rigth: 2}"
    """) == (
        "spec.yaml:4:48: error: type mismatch: both branches of 'if' must have one type: "
        "{left: number, right: number} and {left: number, rigth: number} "
        "(field 'rigth' is not in {left: number, right: number})\n"
        " 4 |   motors: \"if go then {left: 1, right: 2} else {left: 1, rigth: 2}\"\n"
        "   |                                                ^^^^^^^^^^^^^^^^^^^\n"
        "  hint: did you mean 'right'?")


def test_a_misspelt_field_read_is_guessed(spec_file):
    assert message(spec_file, "name: t\ninputs: {p: '{left: Int, right: Int}'}\noutputs:\n  y: p.rigth\n") == (
        "spec.yaml:4:6: error: this record has no field 'rigth'\n"
        " 4 |   y: p.rigth\n"
        "   |      ^^^^^^^\n"
        "  hint: did you mean 'right'?")


def test_the_motors_record_misspelt(spec_file):
    text = message(spec_file, "name: t\noutputs:\n  motors: \"{left: 1, rigth: 2}\"\n")
    assert text.splitlines()[0] == (
        "spec.yaml:3:12: error: type mismatch: 'motors' (wheel speeds) must be {left: number, right: number}, "
        "but it is {left: number, rigth: number} (field 'rigth' is not in {left: number, right: number})")
    assert text.splitlines()[-1] == "  hint: did you mean 'right'?"


# ---- found by tests/fuzzing.py -------------------------------------------------------------
def test_an_equals_sign_is_text_not_a_yaml_value_tag(spec_file):
    # SafeLoader resolves a bare '=' to a tag it cannot construct: a ConstructorError before
    assert message(spec_file, "name: =\n").splitlines()[0] == (
        "spec.yaml:1:7: error: 'name': string should match pattern '^[A-Za-z][A-Za-z0-9_-]*$'")


def test_a_duration_past_every_float(spec_file):
    assert message(spec_file, "name: a\nsignals:\n  t: {every: " + "9" * 400 + "}\noutputs: {y: t}\n") \
        .splitlines()[0] == ("spec.yaml:3:14: error: 'every' must be from 1e-06 to 1e+09 seconds, "
                             "not a number of more than 40 digits")


def test_a_library_module_name_too_long_for_a_file(spec_file):
    name = "m" + "9" * 300
    assert message(spec_file, f"name: a\nuse: [{name}]\noutputs: {{y: 1}}\n").splitlines()[0] == (
        f"spec.yaml:2:7: error: unknown library module '{name}'")


def test_a_yaml_record_key_that_is_not_a_field_name(spec_file):
    assert message(spec_file, 'name: ir\noutputs:\n  o:\n    ir": infrared\n') == (
        "spec.yaml:4:5: error: 'ir\"' is not a field name\n"
        " 4 |     ir\": infrared\n"
        "   |     ^^^\n"
        "  hint: field names start with a lower-case letter, then letters, digits and _")
