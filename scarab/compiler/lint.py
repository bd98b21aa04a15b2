"""Pass 8: warnings with codes, for specs that compile but are probably wrong.

| code | what |
|------|------|
| W001 | a signal that nothing uses |
| W002 | a signal that reaches no output |
| W003 | a switch stage that can never be entered |
| W004 | a form over a signal that never fires after the start tick |
| W005 | a param nothing uses |
| W006 | motor values outside the robot's range (+-127 speed units) |
| W007 | an input nothing reads |
| W008 | an async signal requested at every sensor reading (no ``on:``) |

Only the root spec's own definitions are linted; a module's signals are exports.
"""
from __future__ import annotations

import math

import networkx as nx

from ..dsl import ast as A
from .diagnostics import Diagnostic
from .resolve import span_of
from .robot import MOTOR_LIMIT


def _w(code: str, message: str, span, hint: str | None = None) -> Diagnostic:
    return Diagnostic("warning", message, span, hint, code=code)


class Lint:
    """What the forms' lint hooks use: the dependencies, the live signals, and ``warn``."""

    def __init__(self, linked, deps, graph: nx.DiGraph):
        self.linked, self.deps, self.graph = linked, deps, graph
        # signals that fire after the start tick: the inputs and timers, and what they reach
        self.live: set[str] = set()
        for g, n in linked.nodes.items():
            if n.form.fires_by_itself:
                self.live.add(g)
                self.live |= nx.descendants(graph, g)

    warn = staticmethod(_w)

    def reads_sensors(self, gid: str) -> bool:
        """True when node ``gid`` is a robot sensor or depends on one (it fires at every reading)."""
        return any(self.linked.nodes[g].robot_input is not None for g in nx.ancestors(self.graph, gid) | {gid})

    @staticmethod
    def is_false(e: A.Node) -> bool:
        """True when ``e`` is the literal False."""
        return isinstance(e, A.Lit) and e.value is False


def run_lint(linked, deps, graph: nx.DiGraph, ir: dict, typed) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    root = linked.root.path
    nodes = linked.nodes
    outputs = [g for g, n in nodes.items() if n.form.emits]
    reaches_output: set[str] = set(outputs)
    for o in outputs:
        reaches_output |= nx.ancestors(graph, o)
    mine = [g for g, n in nodes.items()
            if n.scope.path == root and n.robot_input is None and n.host_input is None and not n.bound]
    for g in sorted(mine):
        n = nodes[g]
        if n.form.emits:
            continue
        users = list(graph.successors(g))
        what = "input" if n.form.source == "input" else "signal"
        if not users:
            code = "W007" if n.form.source == "input" else "W001"
            out.append(_w(code, f"{what} '{g}' is never used", n.span, "remove it, or use it in an output"))
        elif outputs and g not in reaches_output:
            out.append(_w("W002", f"{what} '{g}' does not reach any output", n.span,
                          "only signals that lead to an output affect the robot"))
    # the forms' own checks: W003 (a switch's stages), W004 (forms over signals that never fire)
    lint = Lint(linked, deps, graph)
    for g in sorted(mine):
        out.extend(nodes[g].form.lint(lint, g, nodes[g]))
    # W005: params
    used_params: set[str] = set()
    for d in deps.values():
        used_params |= d.params
    for g, p in sorted(linked.params.items()):
        if p.scope.path == root and g not in used_params and not p.overridden:
            out.append(_w("W005", f"param '{g}' is never used", p.span, "remove it, or use it"))
    # W006: motor range
    memo: dict = {}
    for g in outputs:
        n = nodes[g]
        if n.output.rsplit(".", 1)[-1] != "motors":
            continue
        fields = _record_intervals(n.sig.exprs["expr"], linked, memo)
        for name, iv in sorted((fields or {}).items()):
            if iv is not None and (iv[0] < -MOTOR_LIMIT or iv[1] > MOTOR_LIMIT):
                bad = iv[1] if iv[1] > MOTOR_LIMIT else iv[0]
                out.append(_w("W006", f"motors.{name} can be {_number(bad)}, outside the robot's range of -{MOTOR_LIMIT}..{MOTOR_LIMIT}",
                              n.span, f"the robot clamps it to +-{MOTOR_LIMIT}; use clamp(-{MOTOR_LIMIT}, {MOTOR_LIMIT}, x) to say so"))
    out.sort(key=lambda d: (d.span.file, d.span.line, d.span.col, d.code) if d.span else ("", 0, 0, d.code))
    return out


def _number(x: float) -> str:
    """A bound for a message: ``200``, ``1e+40``, or past what a Float holds."""
    if math.isinf(x):
        return "more than 1e+308" if x > 0 else "less than -1e+308"
    return f"{x:g}"


def _float(v) -> float:
    """A bound as a Float (intervals are Floats, so nothing they compute can take long)."""
    try:
        return float(v)
    except OverflowError:
        return math.inf if v > 0 else -math.inf


def _record_intervals(e: A.Node, linked, memo: dict) -> dict | None:
    if isinstance(e, A.Record):
        return {k: _interval(v, linked, memo) for k, v in e.fields}
    if isinstance(e, A.If):
        a, b = _record_intervals(e.then, linked, memo), _record_intervals(e.other, linked, memo)
        if a is None or b is None:
            return a or b
        return {k: _union(a.get(k), b.get(k)) for k in a.keys() | b.keys()}
    if isinstance(e, A.Let):
        return _record_intervals(e.body, linked, memo)
    return None


def _union(a, b):
    if a is None or b is None:
        return a or b
    return (min(a[0], b[0]), max(a[1], b[1]))


def _interval(e: A.Node, linked, memo: dict, depth: int = 0):
    """Bounds of a numeric expression when they can be known statically, else None.

    ``memo`` keeps each param's bounds, so a param used twice is looked at once.
    """
    if depth > 50:
        return None
    if isinstance(e, A.Lit) and isinstance(e.value, (int, float)) and not isinstance(e.value, bool):
        return (_float(e.value), _float(e.value))
    if isinstance(e, A.Name) and e.ref and e.ref[0] == "param":
        if e.ref[1] not in memo:
            memo[e.ref[1]] = _interval(linked.params[e.ref[1]].expr, linked, memo, depth + 1)
        return memo[e.ref[1]]
    if isinstance(e, A.If):
        a, b = _interval(e.then, linked, memo, depth + 1), _interval(e.other, linked, memo, depth + 1)
        return None if a is None or b is None else _union(a, b)
    if isinstance(e, A.UnOp) and e.op == "-":
        a = _interval(e.operand, linked, memo, depth + 1)
        return None if a is None else (-a[1], -a[0])
    if isinstance(e, A.BinOp) and e.op in ("+", "-", "*"):
        a, b = _interval(e.left, linked, memo, depth + 1), _interval(e.right, linked, memo, depth + 1)
        if a is None or b is None:
            return None
        if e.op == "+":
            r = (a[0] + b[0], a[1] + b[1])
        elif e.op == "-":
            r = (a[0] - b[1], a[1] - b[0])
        else:
            products = [x * y for x in a for y in b]
            r = (min(products), max(products))
        return None if math.isnan(r[0]) or math.isnan(r[1]) else r  # inf - inf: nothing known
    if isinstance(e, A.Call) and isinstance(e.fn, A.Name) and e.fn.ref and e.fn.ref[0] == "builtin":
        ivs = [_interval(a, linked, memo, depth + 1) for a in e.args]
        if e.fn.ref[1] == "clamp" and len(ivs) == 3 and ivs[0] and ivs[1]:
            return (ivs[0][0], ivs[1][1])
        if e.fn.ref[1] in ("min", "max") and len(ivs) == 2 and all(ivs):
            f = min if e.fn.ref[1] == "min" else max
            return (f(ivs[0][0], ivs[1][0]), f(ivs[0][1], ivs[1][1]))
    if isinstance(e, A.Let):
        return _interval(e.body, linked, memo, depth + 1)
    return None
