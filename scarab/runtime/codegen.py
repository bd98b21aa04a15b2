"""Turn a plan into Python source: generated names, repr literals, allow-listed calls.

The plan's IR is checked node by node against a closed set of forms before any
text is written, so a plan read from a file (a recording, a cached build) cannot
smuggle code in: identifiers are generated (``V[3]``, ``l7``, ``u2``, ``r_sqrt``),
every literal is written with ``repr`` after its type is checked, and every call goes
to a function of ``scarab.runtime.lib.RT``.
"""
from __future__ import annotations

import math
import re

from .lib import RT

RAISING = {"sqrt", "asin", "acos", "log", "min", "max", "round", "floor", "ceil", "truncate", "range",
           "map", "filter", "fold", "any2", "all2", "div", "idiv", "mod", "ipow", "fpow", "index"}
_LOCAL = re.compile(r"^l[0-9]+$")
_FIELD = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_BIN = {"+", "-", "*", "==", "!=", "<", "<=", ">", ">=", "and", "or"}


class PlanError(ValueError):
    """The plan is not one this runtime can run (corrupt, or from another version)."""


def _check(cond: bool, what: str) -> None:
    if not cond:
        raise PlanError(f"invalid plan: {what}")


class _Expr:
    def __init__(self, n_nodes: int, n_params: int, n_funcs: int):
        self.n_nodes, self.n_params, self.n_funcs = n_nodes, n_params, n_funcs
        self.rt_used: set[str] = set()
        self.tmp = 0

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
        t = f"t{self.tmp}"
        self.tmp += 1
        out = [f"({t} := {src})"]
        for i, sub in enumerate(pat[1]):
            out += self.pat_bind(sub, f"{t}[{i}]")
        return out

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
            return f"V[{e[1]}]"
        if op == "param":
            _check(isinstance(e[1], int) and 0 <= e[1] < self.n_params, "param index")
            return f"K[{e[1]}]"
        if op == "func":
            _check(isinstance(e[1], int) and 0 <= e[1] < self.n_funcs, "function index")
            return f"u{e[1]}"
        if op == "local":
            _check(isinstance(e[1], str) and bool(_LOCAL.match(e[1])), "local name")
            return e[1]
        if op == "builtin":
            return self.rt(e[1])
        if op == "call_rt":
            return f"{self.rt(e[1])}({', '.join(self(a) for a in e[2])})"
        if op == "call":
            return f"({self(e[1])})({', '.join(self(a) for a in e[2])})"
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
            parts = []
            for pat, val in e[1]:
                parts += self.pat_bind(pat, self(val))
            return f"({', '.join(parts)}, {self(e[2])})[-1]"
        if op == "lambda":
            names, binds = self.params(e[1], "lambda parameter")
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
        if op == "record":
            return "{" + ", ".join(f"{self.key(k)}: {self(v)}" for k, v in e[1]) + "}"
        if op == "update":
            return "{**" + self(e[1]) + "".join(f", {self.key(k)}: {self(v)}" for k, v in e[2]) + "}"
        if op == "tuple":
            items = [self(i) for i in e[1]]
            return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"
        if op == "list":
            return "[" + ", ".join(self(i) for i in e[1]) + "]"
        raise PlanError(f"invalid plan: unknown expression form {op!r}")

    def params(self, pats: list, what: str) -> tuple[list[str], list[str]]:
        """Parameter names for ``pats``, and the walrus bindings that unpack tuple patterns."""
        names: list[str] = []
        binds: list[str] = []
        for pat in pats:
            if pat[0] == "var":
                _check(bool(_LOCAL.match(pat[1])), what)
                names.append(pat[1])
                continue
            t = f"t{self.tmp}"
            self.tmp += 1
            names.append(t)
            if pat[0] == "ptuple":
                for i, sub in enumerate(pat[1]):
                    binds += self.pat_bind(sub, f"{t}[{i}]")
            else:
                _check(pat[0] == "wild", what)
        return names, binds

    def key(self, k) -> str:
        _check(isinstance(k, str) and bool(_FIELD.match(k)), "field name")
        return repr(k)

    def rt(self, name) -> str:
        _check(isinstance(name, str) and name in RT and bool(_FIELD.match(name)), f"runtime function {name!r}")
        self.rt_used.add(name)
        return f"r_{name}"


def may_raise(e) -> bool:
    """True if evaluating the IR expression can raise (a guarded call, an index, a user call)."""
    if not isinstance(e, list):
        return False
    if e and e[0] == "call_rt" and e[1] in RAISING:
        return True
    if e and e[0] == "call":
        return True
    return any(may_raise(x) for x in e[1:] if isinstance(x, list))


# ---- whole programs ------------------------------------------------------------
ALWAYS = {"lift", "output", "fold", "merge", "count", "prev", "sample", "switch", "history"}


class _Writer:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.depth = 1

    def __call__(self, text: str) -> None:
        self.lines.append("    " * self.depth + text)


def generate(plan: dict) -> str:
    """The Python source of a plan: a ``build(V, S, K, RT, fault, sched)`` function."""
    nodes = plan["nodes"]
    _check(isinstance(nodes, list) and all(n.get("id") == i for i, n in enumerate(nodes)), "node ids")
    E = _Expr(len(nodes), len(plan["params"]), len(plan["functions"]))
    w = _Writer()
    body: list[str] = []
    w.lines = body
    # user functions
    for i, f in enumerate(plan["functions"]):
        names, binds = E.params(f["params"], "function parameter")
        w(f"def u{i}({', '.join(names)}):")
        w.depth += 1
        for b in binds:
            w(b)
        w(f"return {E(f['body'])}")
        w.depth -= 1
    # params, in dependency order
    w("def params():")
    w.depth += 1
    w("pass")
    for i, p in enumerate(plan["params"]):
        w(f"K[{i}] = {E(p['expr'])}")
    w.depth -= 1
    # switches get a helper each
    for n in nodes:
        if n["kind"] == "switch":
            _switch(w, E, n)
    _init(w, E, nodes)
    events = {}
    for src, reach in sorted(plan["reach"].items(), key=lambda kv: (kv[0] != "start", kv[0])):
        _check(all(isinstance(r, int) and 0 <= r < len(nodes) for r in reach), "reach")
        if src == "start":
            events["start"] = _event(w, E, nodes, None, reach, "ev_start")
        else:
            sid = int(src)
            events[sid] = _event(w, E, nodes, sid, reach, f"ev_{sid}")
    table = ", ".join(f"{k!r}: {v}" for k, v in events.items())
    w(f"return init, params, {{{table}}}")
    head = ["def build(V, S, K, RT, fault, sched, MISSING, state):"]
    for name in sorted(E.rt_used):
        head.append(f"    r_{name} = RT[{name!r}]")
    return "\n".join(head + body) + "\n"


def _guard(w: _Writer, e_list: list, lines: list[str], node: int, on_error: list[str] | None = None) -> None:
    """Write ``lines``; wrapped in try/except when any expression can fail."""
    if any(may_raise(e) for e in e_list):
        w("try:")
        w.depth += 1
        for ln in lines:
            w(ln)
        w.depth -= 1
        w("except Exception as exc:")
        w.depth += 1
        w(f"fault({node}, exc, now)")
        for ln in on_error or []:
            w(ln)
        w.depth -= 1
    else:
        for ln in lines:
            w(ln)


def _init(w: _Writer, E: _Expr, nodes: list[dict]) -> None:
    w("def init(now):")
    w.depth += 1
    w("pass")
    for n in nodes:
        i, k = n["id"], n["kind"]
        ex = n.get("exprs", {})
        over = n.get("over", [])
        zero = [f"V[{i}] = {E(n['zero'])}"] if "zero" in n else []
        if k == "input":
            _guard(w, [n["init"]], [f"V[{i}] = {E(n['init'])}"], i, [f"V[{i}] = None"])
        elif k in ("lift", "output"):
            _guard(w, [ex["expr"]], [f"V[{i}] = {E(ex['expr'])}"], i, zero)
        elif k == "sample":
            _guard(w, [ex["sample"]], [f"V[{i}] = {E(ex['sample'])}"], i, zero)
        elif k == "fold":
            _guard(w, [ex["init"]], [f"V[{i}] = {E(ex['init'])}"], i, zero)
        elif k in ("merge", "drop_repeats"):
            w(f"V[{i}] = V[{over[0]}]")
        elif k in ("keep_if", "prev", "delay"):
            if "init" in ex:
                _guard(w, [ex["init"]], [f"V[{i}] = {E(ex['init'])}"], i, zero)
            else:
                w(f"V[{i}] = V[{over[0]}]")
            if k == "prev":  # before the signal's second event, prev is its init (report 2.2)
                w(f"S[{i}] = V[{i}]")
            if k == "delay":
                w(f"S[{i}] = state.DelayState({float(n['opts']['by'])!r}, {int(n['opts']['max'])!r}, sched, {i})")
        elif k == "count":
            w(f"V[{i}] = 0")
        elif k == "history":
            w(f"S[{i}] = state.HistoryState({float(n['opts']['over'])!r}, {int(n['opts']['max'])!r}, sched, {i}, V[{over[0]}])")
            w(f"V[{i}] = S[{i}].values()")
        elif k == "every":
            period = float(n["opts"]["every"])
            w(f"V[{i}] = 0.0")
            w(f"S[{i}] = {period!r}")
            w(f"sched({i}, {period!r})")
        elif k == "sync":
            w(f"V[{i}] = (V[{over[0]}], V[{over[1]}])")
            w(f"S[{i}] = state.SyncState({int(n['opts']['max'])!r})")
        elif k == "switch":
            w(f"S[{i}] = [0, False]")
            _guard(w, [ex.get("until0", ["lit", True]), ex["value0"]],
                   [f"S[{i}][1] = not ({E(ex['until0'])})" if "until0" in ex else "pass",
                    f"V[{i}] = {E(ex['value0'])}"], i, zero)
        else:
            raise PlanError(f"invalid plan: unknown node kind {k!r}")
    w.depth -= 1


def _switch(w: _Writer, E: _Expr, n: dict) -> None:
    """A helper that advances the stage (a condition counts once seen false) and returns the value."""
    i = n["id"]
    ex = n["exprs"]
    stages = int(n["opts"]["stages"])
    w(f"def sw_{i}(now):")
    w.depth += 1
    w(f"st = S[{i}]")
    w("k = st[0]")
    first = True
    for s in range(stages):
        if f"until{s}" not in ex:
            continue
        w(f"{'if' if first else 'elif'} k == {s}:")
        first = False
        w.depth += 1
        w(f"c = {E(ex[f'until{s}'])}")
        w("if st[1] and c:")
        w.depth += 1
        w(f"st[0] = k = {s + 1}")
        nxt = f"until{s + 1}"
        w(f"st[1] = not ({E(ex[nxt])})" if nxt in ex else "st[1] = False")
        w.depth -= 1
        w("elif not c:")
        w.depth += 1
        w("st[1] = True")
        w.depth -= 2
    values = [E(ex[f"value{s}"]) for s in range(stages)]
    expr = values[-1]
    for s in range(stages - 2, -1, -1):
        expr = f"({values[s]} if k == {s} else {expr})"
    w(f"return {expr}")
    w.depth -= 1


def _event(w: _Writer, E: _Expr, nodes: list[dict], src: int | None, reach: list[int], fname: str) -> str:
    """One event function: update the reachable nodes in plan order, return fired outputs."""
    reach_set = set(reach)
    static: set[int] = set()  # nodes that certainly fire in this event
    flags: set[int] = set()  # nodes whose firing is decided at run time
    if src is None:
        w(f"def {fname}(now):")
    elif nodes[src]["kind"] == "input":
        w(f"def {fname}(x, now):")
    else:
        w(f"def {fname}(now):")
    w.depth += 1
    out: list[str] = []
    blocks: list[tuple[int, str]] = []

    def fired(j: int) -> str | None:
        if j in static:
            return "True"
        if j in flags:
            return f"f{j}"
        return None

    if src is not None:
        k = nodes[src]["kind"]
        if k == "input":
            w(f"V[{src}] = x")
            static.add(src)
        elif k == "every":
            w(f"V[{src}] = now")
            w(f"sched({src}, now + S[{src}])")
            static.add(src)
        elif k == "delay":
            w(f"r = S[{src}].pop(now)")
            w("if r is MISSING:")
            w("    return ()")
            w(f"V[{src}] = r")
            static.add(src)
        elif k == "history":
            w(f"r = S[{src}].expire(now)")
            w("if r is MISSING:")
            w("    return ()")
            w(f"V[{src}] = r")
            static.add(src)
    pending_flags: list[int] = []
    code: list[str] = []
    saved = w.lines
    w.lines = code
    for j in reach:
        n = nodes[j]
        k = n["kind"]
        trig = [t for t in n["triggers"] if fired(t) is not None]
        if src is None and not n["triggers"]:
            cond = "True"
        elif not trig:
            continue
        elif any(fired(t) == "True" for t in trig):
            cond = "True"
        else:
            cond = " or ".join(fired(t) for t in trig)
        ex = n.get("exprs", {})
        over = n.get("over", [])
        exprs = list(ex.values())
        certain = cond == "True" and k in ALWAYS and not any(may_raise(e) for e in exprs)
        if k in ("keep_if", "drop_repeats", "sync", "delay") or not certain:
            if k != "delay":
                flags.add(j)
                pending_flags.append(j)
        else:
            static.add(j)
        set_flag = [] if j in static or k == "delay" else [f"f{j} = True"]
        if cond != "True":
            w(f"if {cond}:")
            w.depth += 1
        if k in ("lift", "output"):
            _guard(w, exprs, [f"V[{j}] = {E(ex['expr'])}"] + set_flag, j)
        elif k == "fold":
            _guard(w, [ex["step"]], [f"V[{j}] = {E(ex['step'])}"] + set_flag, j)
        elif k == "sample":
            _guard(w, [ex["sample"]], [f"V[{j}] = {E(ex['sample'])}"] + set_flag, j)
        elif k == "merge":
            first = True
            for t in over:
                f = fired(t)
                if f is None:
                    continue
                if f == "True":
                    w(("" if first else "else: ") + f"V[{j}] = V[{t}]")
                    break
                w(f"{'if' if first else 'elif'} {f}:")
                w(f"    V[{j}] = V[{t}]")
                first = False
            for ln in set_flag:
                w(ln)
        elif k == "keep_if":
            s = over[0]
            _guard(w, [ex["when"]], [f"if {E(ex['when'])}:", f"    V[{j}] = V[{s}]", f"    f{j} = True"], j)
        elif k == "drop_repeats":
            s = over[0]
            w(f"if V[{s}] != V[{j}]:")
            w(f"    V[{j}] = V[{s}]")
            w(f"    f{j} = True")
        elif k == "count":
            w(f"V[{j}] += 1")
            for ln in set_flag:
                w(ln)
        elif k == "prev":
            s = over[0]
            w(f"V[{j}] = S[{j}]")
            w(f"S[{j}] = V[{s}]")
            for ln in set_flag:
                w(ln)
        elif k == "delay":
            w(f"S[{j}].push(now, V[{over[0]}])")
        elif k == "history":
            w(f"V[{j}] = S[{j}].push(now, V[{over[0]}])")
            for ln in set_flag:
                w(ln)
        elif k == "sync":
            a, b = over
            fa, fb = fired(a) or "False", fired(b) or "False"
            w(f"r = S[{j}].step({fa}, V[{a}], {fb}, V[{b}])")
            w("if r is not MISSING:")
            w(f"    V[{j}] = r")
            w(f"    f{j} = True")
        elif k == "switch":
            _guard(w, exprs, [f"V[{j}] = sw_{j}(now)"] + set_flag, j)
        else:
            raise PlanError(f"invalid plan: node kind {k!r} cannot be updated")
        if cond != "True":
            w.depth -= 1
        if k == "output" and fired(j) is not None:
            out.append((j, n["output"]))
    w.lines = saved
    if pending_flags:
        w(" = ".join(f"f{j}" for j in pending_flags) + " = False")
    for ln in code:
        w.lines.append(ln)
    if not out:
        w("return ()")
    elif all(fired(j) == "True" for j, _ in out):
        w("return [" + ", ".join(f"({E.lit(name)}, V[{j}])" for j, name in out) + "]")
    else:
        w("o = []")
        for j, name in out:
            f = fired(j)
            w((f"if {f}: " if f != "True" else "") + f"o.append(({E.lit(name)}, V[{j}]))")
        w("return o")
    w.depth -= 1
    return fname
