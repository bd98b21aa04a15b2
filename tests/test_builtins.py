"""The built-in table: every entry that can fail says so, in words, and its fast form fails with it.

Each entry is probed over values of its type (edge values included: zeros, infinities,
NaN, Ints too large for a Float, empty lists, functions that fail).  An entry that
fails on one of them without saying so would run unguarded in generated code, and its
failure would be an internal error instead of a runtime fault with its location.
"""
from __future__ import annotations

import itertools
import math
import os
import re

from scarab.dsl import types as T
from scarab.lib import mesh, points
from scarab.runtime.builtins import BY_NAME, RT, TABLE, Builtin
from scarab.runtime.codegen.expr import ExprWriter, may_raise
from scarab.runtime import lib as L
from scarab.runtime.lib import EvalError
from scarab.runtime.values import Just

INTS = [0, 1, -1, 2, -3, 10**6 + 1, 10**400, -(10**400), 10**5000]
FLOATS = [0.0, -0.0, 1.0, -1.0, 0.5, -2.5, 3.0, 1e308, -1e308, 5e-324, math.inf, -math.inf, math.nan]


def _boom(*_):
    raise EvalError("a user function failed")


def samples(t: T.Type, small: bool = False) -> list:
    """Values of type ``t``, edge values first among the small ones."""
    t = T.prune(t)
    if isinstance(t, T.TRecord):  # every field's values, edge values included, side by side
        values = {k: samples(v, small) for k, v in t.fields.items()}
        n = max((len(v) for v in values.values()), default=1)
        return [{k: v[i % len(v)] for k, v in values.items()} for i in range(min(n, 2) if small else n)]
    name = t.name
    if name in ("Int", "Float"):
        values = INTS if name == "Int" else FLOATS
        return values[:4] if small else values
    if name == "Bool":
        return [True, False]
    if name in ("String", "Tag"):
        return ["", "a"]
    if name == "List":
        few, all_ = samples(t.args[0], True), samples(t.args[0])
        return [[], few[:1], few[:3], all_[-3:]]
    if name == "Maybe":
        return [None] + [Just(x) for x in samples(t.args[0], True)[:2]]
    if name == "Tuple":
        return [tuple(samples(a, True)[i % 2] for a in t.args) for i in range(2)]
    if name == "Fun":
        results = samples(t.args[-1], True)[:2]
        return [(lambda *_, r=r: r) for r in results] + [_boom]
    # the navigation library's opaque values, and the zero a signal of their type holds
    # when its init failed (the plan's zero of an opaque type: 0)
    if name == "Points":
        return [points.EMPTY, points.points_of([(0.0, 0.0), (45.0, 15.0), (-30.0, 900.0)]), 0]
    if name == "Mesh":
        empty = mesh.make(30.0, 35.0, 0)
        return [empty, empty.add([(15.0, 15.0), (45.0, 15.0), (75.0, 45.0)]), mesh.make(2.5, 0.0, 2), 0]
    raise TypeError(f"no samples of {T.show(t)}")


def _vars(t: T.Type, out: list) -> list:
    t = T.prune(t)
    if isinstance(t, T.TVar):
        if t not in out:
            out.append(t)
    elif isinstance(t, T.TCon):
        for x in t.args:
            _vars(x, out)
    elif isinstance(t, T.TRecord):
        for x in t.fields.values():
            _vars(x, out)
    return out


def instances(entry: Builtin):
    """The entry's parameter types, once for each concrete choice of its type variables."""
    for ft in entry.types():
        vs = _vars(ft, [])
        choices = [[T.INT, T.FLOAT] if v.kind == T.NUMBER else [T.INT, T.FLOAT, T.STRING] if v.kind == T.COMPARABLE
                   else [T.STRING, T.List(T.INT)] if v.kind == T.APPENDABLE else [T.INT, T.STRING] for v in vs]
        for combo in itertools.product(*choices):
            for v, c in zip(vs, combo):
                v.ref = c
            yield list(T.prune(ft).args[:-1])
            for v in vs:
                v.ref = None


#: arguments of their own for library entries whose failures the samples of their types miss
#: (the generic samples put no infinity or NaN inside tuples)
_EMPTY_MESH = mesh.make(30.0, 35.0, 0)
EXTRA = {
    "points_of": [([(math.nan, 0.0)],)],
    "points_add": [(points.EMPTY, [(math.inf, 1.0)])],
    "mesh_add": [(_EMPTY_MESH, [(0.0, math.nan)])],
    "mesh_cell": [(_EMPTY_MESH, (math.inf, 0.0))],
    "next_target": [(_EMPTY_MESH, Just((1.0, [(0, 0), (1, 1)])), (math.nan, 0.0))],
}


def probe(entry: Builtin, work_left: int | None = None):
    """(arguments, result or the exception raised) over the samples of the entry's type and its
    EXTRA, each call in a tick of its own with ``work_left`` items of work (None: a whole tick's)."""
    every = (args for params in instances(entry) for args in itertools.product(*(samples(p) for p in params)))
    for args in itertools.chain(every, EXTRA.get(entry.rt, ())):
        L.tick()
        if work_left is not None:
            L._work.left = work_left
        try:
            yield args, entry.run(*args)
        except Exception as exc:  # noqa: BLE001 - what the probe looks for
            yield args, exc


def unmarked_failures(table) -> list[str]:
    """The entries that fail on some value of their type but do not say they can fail."""
    return [e.rt for e in table if e.fails is None and any(isinstance(r, Exception) for _, r in probe(e))]


def test_every_entry_has_a_type_and_every_named_one_is_callable_by_its_name():
    for e in TABLE:
        assert e.types(), e.rt
        assert e.rt in RT and RT[e.rt] is e.run
        if e.name is not None:
            assert any(o.entry is e for o in BY_NAME[e.name].values())


def test_every_entry_that_can_fail_says_so():
    assert unmarked_failures(TABLE) == []


def test_removing_sqrt_s_failure_mark_is_caught():
    # the reproducer: without its mark, sqrt(-1) ran unguarded and was an internal error
    table = [e._replace(fails=None) if e.rt == "sqrt" else e for e in TABLE]
    assert unmarked_failures(table) == ["sqrt"]


def test_a_marked_entry_fails_only_with_words_and_does_fail_somewhere():
    for e in TABLE:
        if e.fails is None:
            continue
        errors = [r for _, r in probe(e) if isinstance(r, Exception)]
        if e.work:  # and when the tick's work has run out
            errors += [r for _, r in probe(e, work_left=0) if isinstance(r, Exception)]
        # expect: the mark is not stale, and every failure is an EvalError (a message for the user)
        assert errors, f"{e.rt} is marked as failing ({e.fails}) but never fails"
        assert all(isinstance(x, EvalError) for x in errors), (e.rt, {type(x).__name__ for x in errors})
        assert all(str(x) for x in errors)


def _same(x, y) -> bool:
    if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
        return True
    return type(x) is type(y) and x == y


def _fast_forms(entry: Builtin, args: tuple):
    """The fast text of a call of ``entry`` on ``args`` (as locals, and as literals where it can)."""
    arg_irs = [[["local", f"l{i}"] for i in range(len(args))]]
    if all(isinstance(a, str) or isinstance(a, int) and abs(a) < 10**18 or isinstance(a, float) and math.isfinite(a)
           for a in args):
        arg_irs.append([["lit", a] for a in args])
    for irs in arg_irs:
        E = ExprWriter(0, 0, [])
        E.fast = True
        yield E, E(["call_rt", entry.rt, irs])


def test_fast_forms_fail_exactly_when_the_checked_functions_do():
    checked = 0
    for e in TABLE:
        if e.fast is None:
            continue
        for args, want in probe(e):
            if any(callable(a) for a in args):
                continue
            for E, text in _fast_forms(e, args):
                env = {f"r_{name}": RT[name] for name in E.rt_used}
                env.update({name: eval(const, {"__builtins__": {}}) for const, name in E.consts.items()})  # noqa: S307
                env.update({f"l{i}": a for i, a in enumerate(args)})
                try:
                    got = eval(text, {"__builtins__": {}}, env)  # noqa: S307 - text made by the code generator
                except Exception as exc:  # noqa: BLE001
                    got = exc
                # expect: both fail, or both give the same value
                assert isinstance(got, Exception) == isinstance(want, Exception), (e.rt, args, text, got, want)
                if not isinstance(want, Exception):
                    assert _same(got, want), (e.rt, args, text, got, want)
                checked += 1
    assert checked > 1000


def test_an_entry_that_goes_through_a_list_counts_it_and_the_others_do_not():
    for e in TABLE:
        counted = any(isinstance(r, EvalError) and "more than 10,000,000 list items" in str(r)
                      for _, r in probe(e, work_left=0))
        # expect: with no work left in the tick, exactly the entries marked as working fail for it
        assert counted == e.work, e.rt
        assert not e.work or e.fails is not None, e.rt


def test_calls_of_failing_entries_are_guarded_and_others_are_not():
    for e in TABLE:
        assert may_raise(["call_rt", e.rt, [["lit", 1]]]) == (e.fails is not None), e.rt


def test_every_named_built_in_is_documented():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "docs", "language.md"), encoding="utf-8") as fh:
        text = fh.read()
    section = text[text.index("### Built-in functions"):]
    words = set(re.findall(r"[a-z_0-9]+", section))
    assert sorted(n for n in BY_NAME if n not in words) == []


def test_sin_of_an_infinity_is_a_runtime_fault_with_its_location(run_spec):
    out, program = run_spec("""
        name: sines
        inputs: {x: Float, n: Int}
        signals:
          s: sin(exp(x))
          f: float(n ^ 400)
          big: n ^ 5000
        outputs: {s: s, f: f, text: "show(n ^ 3000)", big: big}
    """, [(1, "x", 0.0), (2, "x", 1000.0), (3, "n", 10), (4, "x", 0.0)])
    # expect: the failing signals do not fire; show writes an Int of 3,001 digits
    assert [(t, n, v) for t, n, v in out if n != "s"] == [(3.0, "text", "1" + "0" * 3000)]
    assert [t for t, n, _ in out if n == "s"] == [1.0, 4.0]
    assert [(f.t, f.node, f.message) for f in program.faults] == [
        (2.0, "s", "sin is not defined for inf"),
        (3.0, "big", "10^5000 has more than 4,000 digits, the most an Int may have"),
        (3.0, "f", "an Int too large for a Float (about 10^400)")]
    assert program.faults[0].location.endswith("spec.yaml:4:3")
