"""Pass 9: the plan, a JSON-able description of the checked program.

The plan holds typed expression trees in a small IR (lists like ``["bin", "+", a, b]``),
the nodes in their evaluation order, and for every event source (each input, each
timer node, and the start tick) the nodes it can reach.  Everything is emitted in a
stable order, so compiling the same spec twice gives byte-identical plans.  The
runtime turns a plan into Python (``scarab.runtime.codegen``) without needing the
compiler, lark, networkx or pydantic.
"""
from __future__ import annotations

import networkx as nx

from ..dsl import ast as A
from ..dsl import types as T
from ..runtime.builtins import BY_NAME, CONSTANTS
from ..runtime.codegen import plan_digest
from .link import Linked, NodeInfo
from .resolve import Deps
from ..robots.constants import CONSTANTS as ROBOT_CONSTANTS
from ..robots.host import HOST_INPUTS
from .robot import ROBOT_INPUTS

PLAN_VERSION = 1


class _IR:
    def __init__(self, ids: dict[str, int], params: dict[str, int], funcs: dict[str, int],
                 consts: dict[tuple[str, str], int]):
        self.ids, self.params, self.funcs, self.consts = ids, params, funcs, consts
        self.in_arith = False  # translating an operand of Int + - *

    def pat(self, p: A.Node):
        if isinstance(p, A.PName):
            return ["var", p.var]
        if isinstance(p, A.PWild):
            return ["wild"]
        return ["ptuple", [self.pat(i) for i in p.items]]

    def int_arith(self, n: A.BinOp, a, b):
        """Int ``+ - *``, bounded by ``limits.INT_DIGITS``: ``fits`` checks the result.

        A product of two values that are not written numbers is checked at once (squaring
        doubles the digits); the rest is checked where its chain of ``+ - *`` ends, since
        inside one each step adds at most a digit or a written number's digits.
        """
        e = ["bin", n.op, a, b]
        if n.op == "*" and not (_written(n.left) or _written(n.right)):
            return ["call_rt", "fits", [e]]
        if self.in_arith:
            return e
        return ["call_rt", "fits", [e]]

    def __call__(self, n: A.Node):
        if isinstance(n, A.BinOp) and n.op in ("+", "-", "*") and _is_int(n.type):
            outer, self.in_arith = self.in_arith, True  # the operands are inside the chain
            try:
                a, b = self(n.left), self(n.right)
            finally:
                self.in_arith = outer
            return self.int_arith(n, a, b)
        outer, self.in_arith = self.in_arith, False  # anything else ends a chain
        try:
            return self.ir(n)
        finally:
            self.in_arith = outer

    def ir(self, n: A.Node):
        if isinstance(n, A.Lit):
            v = n.value
            if isinstance(v, int) and not isinstance(v, bool) and isinstance(T.prune(n.type), T.TCon) and T.prune(n.type).name == "Float":
                v = float(v)
            return ["lit", v]
        if isinstance(n, A.Tag):
            return ["lit", n.name]
        if isinstance(n, A.NothingLit):
            return ["nothing"]
        if isinstance(n, A.Name):
            kind, target = n.ref
            if kind == "local":
                return ["local", target]
            if kind in ("node", "self"):
                return ["node", self.ids[target]]
            if kind == "param":
                return ["param", self.params[target]]
            if kind == "func":
                return ["func", self.funcs[target]]
            if kind == "const":
                return ["lit", CONSTANTS[target][0]]
            if kind == "rconst":
                return ["rconst", self.consts[target]]
            if kind == "builtin":
                return ["builtin", next(iter(BY_NAME[target].values())).rt]
        if isinstance(n, A.Call):
            args = [self(a) for a in n.args]
            if isinstance(n.fn, A.Tag):
                return ["just", args[0]]
            if isinstance(n.fn, A.Name) and n.fn.ref[0] == "builtin":
                entry = BY_NAME[n.fn.ref[1]][len(n.args)].entry
                rt = entry.float_rt if entry.float_rt is not None and _is_float(n.type) else entry.rt
                return ["call_rt", rt, args]
            return ["call", self(n.fn), args]
        if isinstance(n, A.Field):
            return ["field", self(n.obj), n.name]
        if isinstance(n, A.Index):
            obj_t = T.prune(n.obj.type)
            if isinstance(obj_t, T.TCon) and obj_t.name == "Tuple":
                return ["tindex", self(n.obj), self(n.index)]
            return ["call_rt", "index", [self(n.obj), self(n.index)]]
        if isinstance(n, A.Slice):
            return ["slice", self(n.obj), self(n.lo) if n.lo else None, self(n.hi) if n.hi else None]
        if isinstance(n, A.If):
            return ["if", self(n.cond), self(n.then), self(n.other)]
        if isinstance(n, A.Let):
            return ["let", [[self.pat(p), self(e)] for p, e in n.bindings], self(n.body)]
        if isinstance(n, A.Lambda):
            return ["lambda", [self.pat(p) for p in n.params], self(n.body)]
        if isinstance(n, A.BinOp):
            a, b = self(n.left), self(n.right)
            special = {"/": "div", "//": "idiv", "%": "mod"}
            if n.op in special:
                return ["call_rt", special[n.op], [a, b]]
            if n.op == "^":
                return ["call_rt", "fpow" if _is_float(n.type) else "ipow", [a, b]]
            if n.op == "++":
                return ["call_rt", "append", [a, b]]  # bounded by limits.ITEMS
            return ["bin", n.op, a, b]
        if isinstance(n, A.UnOp):
            return ["un", n.op, self(n.operand)]
        if isinstance(n, A.Record):
            return ["record", [[k, self(v)] for k, v in n.fields]]
        if isinstance(n, A.Update):
            return ["update", self(n.base), [[k, self(v)] for k, v in n.fields]]
        if isinstance(n, A.TupleExpr):
            return ["tuple", [self(i) for i in n.items]]
        if isinstance(n, A.ListExpr):
            return ["list", [self(i) for i in n.items]]
        raise TypeError(f"no IR for {n!r}")


def _is_float(t) -> bool:
    p = T.prune(t)
    return isinstance(p, T.TCon) and p.name == "Float"


def _written(n: A.Node) -> bool:
    """A number written in the spec (``2``, ``-3``)."""
    return isinstance(n, A.Lit) or isinstance(n, A.UnOp) and n.op == "-" and isinstance(n.operand, A.Lit)


def _is_int(t) -> bool:
    p = T.prune(t)
    return isinstance(p, T.TCon) and p.name == "Int"


def zero_ir(t: T.Type):
    """The IR of a type's zero value (the value of an input before its first event)."""
    p = T.prune(t)
    if isinstance(p, T.TRecord):
        fields, _ = T.record_fields(p)
        return ["record", [[k, zero_ir(v)] for k, v in sorted(fields.items())]]
    if isinstance(p, T.TCon):
        simple = {"Int": 0, "Float": 0.0, "Bool": False, "String": "", "Tag": "None"}
        if p.name in simple:
            return ["lit", simple[p.name]]
        if p.name == "List":
            return ["list", []]
        if p.name == "Maybe":
            return ["nothing"]
        if p.name == "Tuple":
            return ["tuple", [zero_ir(a) for a in p.args]]
    return ["lit", 0]


def value_ir(v, t: T.Type):
    """The IR of a Python value of type ``t`` (robot and host input defaults)."""
    p = T.prune(t)
    if isinstance(p, T.TRecord):
        fields, _ = T.record_fields(p)
        return ["record", [[k, value_ir(v[k], fields[k])] for k in fields]]
    if isinstance(p, T.TCon) and p.name == "List":
        return ["list", [value_ir(x, p.args[0]) for x in v]]
    if isinstance(p, T.TCon) and p.name == "Tuple":
        return ["tuple", [value_ir(x, a) for x, a in zip(v, p.args)]]
    return ["lit", v]


class PlanBuilder:
    """What the forms' ``plan`` hooks use: IR, ids, zeros, and the plan's input and output tables."""

    def __init__(self, linked: Linked, deps: dict[str, Deps], ids: dict[str, int], ir: _IR, typed):
        self.linked, self.deps, self.ids, self.ir, self.typed = linked, deps, ids, ir, typed
        self.inputs: dict[str, dict] = {}
        self.outputs: dict[str, int] = {}

    def zero(self, gid: str):
        """The IR of the zero of node ``gid``'s type."""
        return zero_ir(self.typed.nodes[gid])

    def over(self, gid: str, count: int) -> list[int]:
        """The ids of the ``count`` signals node ``gid`` is over, in the order the spec wrote them."""
        # the resolver records them first among the node's triggers, in that order
        return [self.ids[g] for g, _ in self.deps[gid].triggers[:count]]

    def output(self, info: NodeInfo, node: dict) -> None:
        """A robot's ``motors`` with a Float speed is checked to be finite where it is computed:
        a NaN is then a runtime fault at its location (and the robots stop), not a command."""
        name = info.output.rsplit(".", 1)[-1]
        if name == "motors" and (info.output == "motors" or "." in info.output) and "Float" in node["type"]:
            node["exprs"]["expr"] = ["call_rt", "wheel_speeds", [node["exprs"]["expr"]]]

    def input_init(self, gid: str, info: NodeInfo):
        """The IR of an input's value before its first event."""
        t = self.typed.nodes[gid]
        if info.robot_input is not None:
            return value_ir(ROBOT_INPUTS[info.robot_input][1], t)
        if info.host_input is not None:
            return value_ir(HOST_INPUTS[info.host_input].default, t)
        if info.input.init is not None:
            return self.ir(info.input.init)
        return zero_ir(t)


def build_plan(linked: Linked, deps: dict[str, Deps], graph: nx.DiGraph, order: list[str],
               p_order: list[str], f_order: list[str], typed, spec_path: str) -> dict:
    ids = {gid: i for i, gid in enumerate(order)}
    pids = {gid: i for i, gid in enumerate(p_order)}
    fids = {gid: i for i, gid in enumerate(f_order)}
    consts = sorted(linked.constants)
    ir = _IR(ids, pids, fids, {c: i for i, c in enumerate(consts)})
    pb = PlanBuilder(linked, deps, ids, ir, typed)
    nodes = []
    for gid in order:
        info = linked.nodes[gid]
        d = deps[gid]
        node = {
            "id": ids[gid], "name": gid, "kind": info.kind, "type": T.show(typed.nodes[gid]), "loc": str(info.span),
            "triggers": sorted({ids[g] for g, _ in d.triggers}),
            "reads": sorted({ids[g] for g, _ in d.reads} - {ids[g] for g, _ in d.triggers}),
        }
        info.form.plan(pb, gid, info, node)
        nodes.append(node)
    trig = nx.DiGraph()
    trig.add_nodes_from(range(len(order)))
    for n in nodes:
        for s in n["triggers"]:
            trig.add_edge(s, n["id"])
    forms = [linked.nodes[gid].form for gid in order]
    sources = [n["id"] for n, f in zip(nodes, forms) if f.source is not None]
    roots = [n["id"] for n, f in zip(nodes, forms) if f.constant_fires_at_start and not n["triggers"]]
    reach = {str(s): sorted(nx.descendants(trig, s)) for s in sources}
    start: set[int] = set(roots)
    for r in roots:
        start |= nx.descendants(trig, r)
    reach["start"] = sorted(start)
    params = [{"name": g, "type": T.show(typed.params[g]), "expr": ir(linked.params[g].expr),
               "loc": str(linked.params[g].span)} for g in p_order]
    funcs = [{"name": g, "params": [ir.pat(p) for p in linked.functions[g].expr.params],
              "body": ir(linked.functions[g].expr.body), "loc": str(linked.functions[g].span)} for g in f_order]
    robots = sorted(("" if r is None else r) for r in linked.robots)
    profiles = {("" if r is None else r): p for r, p in linked.robots.items() if p is not None}
    plan = {
        "scarab_plan": PLAN_VERSION, "spec": linked.root.name, "path": spec_path,
        "params": params, "functions": funcs, "nodes": nodes, "inputs": pb.inputs, "outputs": pb.outputs,
        "constants": [{"robot": r, "name": n, "type": ROBOT_CONSTANTS[n].type} for r, n in consts],
        "reach": reach, "robots": robots, "robot_profiles": dict(sorted(profiles.items())),
    }
    plan["digest"] = plan_digest(plan)
    return plan
