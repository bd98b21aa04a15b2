"""The expression writer: IR expressions as Python text, in checked or fast form.

Identifiers are generated (``V[3]``, ``v3``, ``l7``, ``u2``, ``c0``, ``r_sqrt``), every
literal is written with ``repr`` after its type is checked, and every call goes to a
function of the built-in table's ``RT``.  Anything else in an expression is a
``PlanError``.  How fast and checked forms work is in ``docs/design.md``.
"""
from __future__ import annotations

import math
import re

from ..builtins import BY_RT, RT
from .check import PlanError, check as _check

_LOCAL = re.compile(r"^l[0-9]+$")
_FIELD = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_BIN = {"+", "-", "*", "==", "!=", "<", "<=", ">", ">=", "and", "or"}


def form_of(e) -> str | None:
    """The form name of an IR expression, None when it is not one (checked later)."""
    return e[0] if isinstance(e, list) and e and isinstance(e[0], str) else None


def is_simple(e) -> bool:
    """Cheap and pure enough to evaluate twice (inlined min/max, squares)."""
    op = form_of(e)
    if op in ("lit", "node", "param", "local", "rconst"):
        return True
    if op == "field" and len(e) == 3:
        return is_simple(e[1])
    if op == "tindex" and len(e) == 3:
        return is_simple(e[1]) and form_of(e[2]) == "lit"
    if op == "call_rt" and e[1] == "index" and isinstance(e[2], list) and len(e[2]) == 2:
        return is_simple(e[2][0]) and form_of(e[2][1]) == "lit"
    return False


def is_const(e, literal_params: list) -> bool:
    """An expression made of literals only (records, lists and tuples of them)."""
    op = form_of(e)
    if op in ("lit", "nothing"):
        return True
    if op == "param":
        return isinstance(e[1], int) and 0 <= e[1] < len(literal_params) and literal_params[e[1]] is not None
    if op == "un" and len(e) == 3 and e[1] == "-":
        return form_of(e[2]) in ("lit", "param") and is_const(e[2], literal_params)
    if op == "record" and isinstance(e[1], list):
        return all(isinstance(kv, list) and len(kv) == 2 and is_const(kv[1], literal_params) for kv in e[1])
    if op in ("list", "tuple") and isinstance(e[1], list):
        return all(is_const(v, literal_params) for v in e[1])
    return False


class Writer:
    """Lines of Python at an indentation depth."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.depth = 1

    def __call__(self, text: str) -> None:
        self.lines.append("    " * self.depth + text)


class _NotInlined(Exception):
    pass


class ExprWriter:
    """Writes IR expressions as Python.

    Two modes.  *Checked* (``fast = False``) calls the guarded runtime functions
    (``r_index``, ``r_div``...), whose errors say what went wrong in words; the init
    pass, params, switches and the *explainers* use it.  *Fast* (``fast = True``)
    writes the operations whose Python form fails exactly when the guarded one does
    inline (``xs[i]``, ``a / b``, ``x * x`` for ``x ^ 2``, ``math.sqrt``); when such
    an operation fails, the program runs the node's explainer (the same expression,
    checked, over the same values: expressions are pure) to get the words.
    """

    def __init__(self, n_nodes: int, n_params: int, funcs: list[dict], n_consts: int = 0):
        self.n_nodes, self.n_params, self.n_consts = n_nodes, n_params, n_consts
        self.funcs = funcs  # the plan's user functions, for inlining
        self.n_funcs = len(funcs)
        self.rt_used: set[str] = set()
        self.tmp = 0
        self.fast = False
        self.loc: dict[int, str] = {}  # node -> Python local holding its value in this event
        self.param_text: list[str | None] = [None] * n_params  # literal params, written inline
        self.consts: dict[str, str] = {}  # constant text -> build-level name
        self.work = False  # the plan calls built-ins that count the tick's work: each event starts a tick

    def fresh(self) -> str:
        t = f"t{self.tmp}"
        self.tmp += 1
        return t

    def lit(self, v) -> str:
        _check(v is None or isinstance(v, (bool, int, str)) or (isinstance(v, float) and math.isfinite(v)), f"literal {v!r}")
        return repr(v)

    def pat_bind(self, pat, src: str) -> list[str]:
        """Walrus assignments binding ``pat`` to the value of the Python expression ``src``."""
        kind = pat[0]
        if kind == "var":
            _check(bool(_LOCAL.match(pat[1])), f"local {pat[1]!r}")
            return [f"({pat[1]} := {src})"]
        if kind == "wild":
            return []  # pure: nothing to evaluate
        _check(kind == "ptuple", f"pattern {kind!r}")
        t = self.fresh()
        out = [f"({t} := {src})"]
        for i, sub in enumerate(pat[1]):
            out += self.pat_bind(sub, f"{t}[{i}]")
        return out

    def pat_target(self, pat) -> str:
        """An assignment target for ``pat``: ``l3``, or ``(l4, (l5, t0))`` to unpack tuples."""
        kind = pat[0]
        if kind == "var":
            _check(bool(_LOCAL.match(pat[1])), f"local {pat[1]!r}")
            return pat[1]
        if kind == "wild":
            return self.fresh()
        _check(kind == "ptuple" and isinstance(pat[1], list) and pat[1], f"pattern {kind!r}")
        items = [self.pat_target(sub) for sub in pat[1]]
        return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"

    def __call__(self, e) -> str:
        _check(isinstance(e, list) and e and isinstance(e[0], str), f"expression {e!r}")
        op = e[0]
        if op == "lit":
            return self.lit(e[1])
        if op == "nothing":
            return "None"
        if op == "just":
            self.rt_used.add("Just")
            return f"r_Just({self(e[1])})"
        if op == "node":
            _check(isinstance(e[1], int) and 0 <= e[1] < self.n_nodes, "node index")
            return self.loc.get(e[1]) or f"V[{e[1]}]"
        if op == "param":
            _check(isinstance(e[1], int) and 0 <= e[1] < self.n_params, "param index")
            return self.param_text[e[1]] or f"k{e[1]}"
        if op == "rconst":  # a robot constant, bound when the program is made
            _check(isinstance(e[1], int) and not isinstance(e[1], bool) and 0 <= e[1] < self.n_consts,
                   "constant index")
            return f"q{e[1]}"
        if op == "func":
            _check(isinstance(e[1], int) and 0 <= e[1] < self.n_funcs, "function index")
            return f"u{e[1]}" if self.fast else f"s_u{e[1]}"
        if op == "local":
            _check(isinstance(e[1], str) and bool(_LOCAL.match(e[1])), "local name")
            return e[1]
        if op == "builtin":
            return self.rt(e[1])
        if op == "call_rt":
            _check(isinstance(e[2], list), "arguments")
            if self.fast:
                inline = self.inline(e[1], e[2])
                if inline is not None:
                    return inline
            return f"{self.rt(e[1])}({', '.join(self.arg(a) for a in e[2])})"
        if op == "call":
            _check(isinstance(e[2], list), "arguments")
            if self.fast and form_of(e[1]) == "func":
                body = self.inlined(e[1][1], e[2])
                if body is not None:
                    return self(body)
            f = self(e[1]) if form_of(e[1]) in ("func", "local") else f"({self(e[1])})"
            return f"{f}({', '.join(self(a) for a in e[2])})"
        if op == "field":
            _check(isinstance(e[2], str) and bool(_FIELD.match(e[2])), "field name")
            return f"{self(e[1])}[{e[2]!r}]"
        if op == "tindex":
            return f"{self(e[1])}[{self(e[2])}]"
        if op == "slice":
            lo = self(e[2]) if e[2] is not None else ""
            hi = self(e[3]) if e[3] is not None else ""
            return f"{self(e[1])}[{lo}:{hi}]"
        if op == "if":
            return f"({self(e[2])} if {self(e[1])} else {self(e[3])})"
        if op == "let":
            _check(isinstance(e[1], list), "let bindings")
            parts = []
            for pat, val in e[1]:
                parts += self.pat_bind(pat, self(val))
            body = self(e[2])
            return f"({', '.join(parts)}, {body})[-1]" if parts else body
        if op == "lambda":
            names, tuples = self.params(e[1], "lambda parameter")
            binds = [b for pat, t in tuples for i, sub in enumerate(pat[1]) for b in self.pat_bind(sub, f"{t}[{i}]")]
            body = self(e[2])
            if binds:
                body = f"({', '.join(binds)}, {body})[-1]"
            return f"(lambda {', '.join(names)}: {body})"
        if op == "bin":
            _check(e[1] in _BIN, f"operator {e[1]!r}")
            return f"({self(e[2])} {e[1]} {self(e[3])})"
        if op == "un":
            _check(e[1] in ("-", "not"), f"operator {e[1]!r}")
            return f"({e[1]} {self(e[2])})" if e[1] == "not" else f"(-{self(e[2])})"
        if op in ("record", "list", "tuple") and is_const(e, self.param_text):
            return self.const(self.build(e))
        if op in ("record", "update", "tuple", "list"):
            return self.build(e)
        raise PlanError(f"invalid plan: unknown expression form {op!r}")

    def arg(self, e) -> str:
        """An argument of a call: an operator's parentheses left out (the call's group it)."""
        text = self(e)
        return text[1:-1] if form_of(e) == "bin" else text

    def build(self, e) -> str:
        op = e[0]
        if op == "record":
            return "{" + ", ".join(f"{self.key(k)}: {self(v)}" for k, v in e[1]) + "}"
        if op == "update":
            return "{**" + self(e[1]) + "".join(f", {self.key(k)}: {self(v)}" for k, v in e[2]) + "}"
        if op == "tuple":
            items = [self(i) for i in e[1]]
            return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"
        return "[" + ", ".join(self(i) for i in e[1]) + "]"

    def inlined(self, i, args: list):
        """The body of user function ``i`` with the arguments in place of its parameters.

        Only for small bodies that bind nothing of their own (no let, no lambda) and
        arguments cheap to evaluate more than once: the call's frame is then saved.
        """
        _check(isinstance(i, int) and 0 <= i < self.n_funcs, "function index")
        f = self.funcs[i]
        if len(args) != len(f["params"]) or not all(is_simple(a) for a in args):
            return None
        subst: dict[str, list] = {}

        def bind(pat, arg) -> None:
            if pat[0] == "var":
                subst[pat[1]] = arg
            elif pat[0] == "ptuple":
                for n, sub in enumerate(pat[1]):
                    bind(sub, ["tindex", arg, ["lit", n]])

        for pat, arg in zip(f["params"], args):
            _check(isinstance(pat, list) and form_of(pat) in ("var", "wild", "ptuple"), "function parameter")
            bind(pat, arg)
        size = [0]

        def walk(e):
            if not isinstance(e, list):
                return e
            size[0] += 1
            op = form_of(e)
            if op in ("let", "lambda") or size[0] > 60:
                raise _NotInlined
            if op == "local":
                if e[1] not in subst:
                    raise _NotInlined
                return subst[e[1]]
            return [walk(x) for x in e]

        try:
            return walk(f["body"])
        except _NotInlined:
            return None

    def const(self, text: str) -> str:
        """A constant record, list or tuple, built once (values are never mutated)."""
        if text not in self.consts:
            self.consts[text] = f"c{len(self.consts)}"
        return self.consts[text]

    def inline(self, name, args: list) -> str | None:
        """The fast form of a runtime call (the built-in table's), or None to call the runtime function."""
        entry = BY_RT.get(name) if isinstance(name, str) else None
        return entry.fast(self, entry, args) if entry is not None and entry.fast is not None else None

    # what the built-ins' fast forms may ask of an argument
    form = staticmethod(form_of)
    simple = staticmethod(is_simple)

    def stmts(self, w: Writer, e, target: str | None) -> None:
        """Write ``e`` as statements assigning its value to ``target`` (None: ``return`` it).

        ``let`` becomes assignments (tuple patterns unpack) and ``if`` an if/elif/else, so
        nothing is allocated to sequence the bindings.
        """
        _check(isinstance(e, list) and e and isinstance(e[0], str), f"expression {e!r}")
        if e[0] == "let":
            for pat, val in e[1]:
                if pat[0] == "wild":
                    continue  # pure: nothing to evaluate
                w(f"{self.pat_target(pat)} = {self(val)}")
            self.stmts(w, e[2], target)
            return
        if e[0] == "if":
            kw = "if"
            while True:
                w(f"{kw} {self(e[1])}:")
                w.depth += 1
                self.stmts(w, e[2], target)
                w.depth -= 1
                e = e[3]
                if not (isinstance(e, list) and e and e[0] == "if"):
                    break
                kw = "elif"
            w("else:")
            w.depth += 1
            self.stmts(w, e, target)
            w.depth -= 1
            return
        text = self(e)
        w(f"return {text}" if target is None else "pass" if text == target else f"{target} = {text}")

    def params(self, pats: list, what: str) -> tuple[list[str], list[tuple[list, str]]]:
        """Parameter names for ``pats``, and the tuple patterns to unpack: (pattern, name)."""
        names: list[str] = []
        tuples: list[tuple[list, str]] = []
        for pat in pats:
            _check(form_of(pat) in ("var", "wild", "ptuple"), what)
            if pat[0] == "var":
                _check(bool(_LOCAL.match(pat[1])), what)
                names.append(pat[1])
                continue
            t = self.fresh()
            names.append(t)
            if pat[0] == "ptuple":
                tuples.append((pat, t))
        return names, tuples

    def key(self, k) -> str:
        _check(isinstance(k, str) and bool(_FIELD.match(k)), "field name")
        return repr(k)

    def rt(self, name) -> str:
        _check(isinstance(name, str) and name in RT and bool(_FIELD.match(name)), f"runtime function {name!r}")
        self.rt_used.add(name)
        return f"r_{name}"


def uses_work(e) -> bool:
    """True if the IR (an expression, or any JSON holding some) calls a built-in that counts
    the tick's work (``lib.charge``), or names one as a value."""
    if not isinstance(e, (list, dict)):
        return False
    if isinstance(e, dict):
        return any(uses_work(v) for v in e.values())
    if e and e[0] in ("call_rt", "builtin") and len(e) > 1 and isinstance(e[1], str):
        entry = BY_RT.get(e[1])
        if entry is not None and entry.work:
            return True
    return any(uses_work(x) for x in e)


def may_raise(e) -> bool:
    """True if evaluating the IR expression can raise (a guarded call, an index, a user call)."""
    if not isinstance(e, list) or not e:
        return False
    if not isinstance(e[0], str):  # a list of expressions (arguments, bindings)
        return any(may_raise(x) for x in e)
    if e[0] == "call_rt":
        entry = BY_RT.get(e[1])  # an unhashable name raises, and the plan is refused
        if entry is not None and entry.fails is not None:
            return True
    if e[0] == "call":
        return True
    return any(may_raise(x) for x in e[1:] if isinstance(x, list))



def count_reads(e, j: int) -> int:
    """How many times the IR expression ``e`` reads node ``j``."""
    if not isinstance(e, list) or not e:
        return 0
    if e[0] == "node":
        return 1 if e[1:] == [j] else 0
    return sum(count_reads(x, j) for x in e if isinstance(x, list))


def nodes_read(e) -> list[int]:
    """The nodes the IR expression ``e`` reads, in increasing order."""
    found: set[int] = set()
    stack = [e]
    while stack:
        x = stack.pop()
        if isinstance(x, list) and x:
            if x[0] == "node" and len(x) == 2 and isinstance(x[1], int):
                found.add(x[1])
            else:
                stack.extend(y for y in x if isinstance(y, list))
    return sorted(found)
