"""Pass 5: resolve every name to what it means, with did-you-mean when it means nothing.

Sets ``Name.ref`` to one of ``("node", gid)``, ``("self", gid)`` (a fold's previous
value), ``("param", gid)``, ``("func", gid)``, ``("builtin", name)``, ``("const", name)``
(``pi``), ``("rconst", (robot, name))`` (a robot constant: ``axle``, ``left.axle``;
scarab/robots/constants.py) or ``("local", var)``, and rewrites qualified names (``r1.infrared``, ``avoid.turn``,
``keys.space``) written as field access into single Names.  The robot's sensors and the
host's inputs (``keys``, ``mouse``: scarab/robots/host.py) need no declaration; the
spec's own names win over them, and an input declared with a dotted name
(``keys.space`` under ``inputs:``) over a host input.  Records each node's dependencies:
*triggers* (make it fire) and *reads* (only sampled), with the span of each use.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from ..dsl import ast as A
from ..robots.constants import CONSTANTS as ROBOT_CONSTANTS
from ..robots.host import HOST_GROUPS, HOST_INPUTS
from ..runtime.builtins import BY_NAME, CONSTANTS
from .diagnostics import Diagnostic, Span, SpecError, did_you_mean
from .frontend import PendingDuration
from .link import Linked, NodeInfo, Scope
from .robot import ROBOT_INPUTS


@dataclass
class Deps:
    triggers: list[tuple[str, Span]] = field(default_factory=list)
    reads: list[tuple[str, Span]] = field(default_factory=list)
    params: set[str] = field(default_factory=set)
    funcs: set[str] = field(default_factory=set)


@dataclass
class _Ctx:
    what: str  # for messages: "a param", "a function", ...
    nodes: str | None  # "trigger" | "read" | None (signals not allowed)
    self_gid: str | None = None
    locals: dict[str, str] = field(default_factory=dict)


def span_of(n: A.Node) -> Span:
    return Span(n.file, n.line, n.col, n.end_line, n.end_col)


class Resolver:
    def __init__(self, linked: Linked):
        self.linked = linked
        self.errors: list[Diagnostic] = []
        self.vars = itertools.count()
        self.deps: dict[str, Deps] = {}

    def error(self, message: str, node: A.Node | Span, hint: str | None = None) -> None:
        span = node if isinstance(node, Span) else span_of(node)
        self.errors.append(Diagnostic("error", message, span, hint))

    # ---- entry --------------------------------------------------------------
    def run(self) -> dict[str, Deps]:
        L = self.linked
        for gid, p in L.params.items():
            d = self.deps.setdefault("param:" + gid, Deps())
            p.expr = self.expr(p.expr, p.scope, _Ctx("a param", None), d)
        for gid, f in L.functions.items():
            d = self.deps.setdefault("func:" + gid, Deps())
            f.expr = self.expr(f.expr, f.scope, _Ctx("a function", None), d)
        for gid in list(L.nodes):
            self.node(L.nodes[gid])
        for gid in L.nodes:  # robot inputs are created as they are first read
            self.deps.setdefault(gid, Deps())
        if self.errors:
            raise SpecError(self.errors, L.sources)
        return self.deps

    def node(self, info: NodeInfo) -> None:
        d = self.deps.setdefault(info.gid, Deps())
        sc = info.scope
        if info.sig is None:  # an input: only its init, which sees no signal
            if info.input is not None and info.input.init is not None:
                info.input.init = self.expr(info.input.init, sc, _Ctx("an input's init", None), d)
            return
        sig = info.sig
        form = info.form
        for role, names in sig.refs.items():
            for name, span in names:
                gid = self.signal_name(name, span, sc)
                if gid is not None:
                    if gid == info.gid:
                        self.error(f"signal '{info.gid}' cannot be defined over itself", span,
                                   "a fold's step sees its previous value under its own name")
                    else:
                        d.triggers.append((gid, span))
        for role, e in list(sig.exprs.items()):
            mode = "trigger" if form.triggers_on(role) else "read"
            ctx = _Ctx(f"signal '{info.gid}'", mode, info.gid if form.sees_self(role) else None)
            sig.exprs[role] = self.expr(e, sc, ctx, d)
        for name, v in list(sig.opts.items()):
            if isinstance(v, PendingDuration):
                sig.opts[name] = self.duration(v, sc, d)

    # ---- durations written with params ------------------------------------------
    def duration(self, pd: PendingDuration, scope: Scope, d: Deps) -> float:
        """The seconds of a duration written as an expression (``every: update_interval``):
        numbers, params, ``pi`` and + - * /, worked out now, so the plan holds a number as
        for ``every: 1s`` (an error, and 1.0, when it is not one or not in its bounds)."""
        f = pd.field
        node = self.expr(pd.node, scope, _Ctx("a duration", None), d)
        used: dict[str, float] = {}
        seconds = self.seconds(node, set(), used)
        if seconds is None:
            return 1.0
        text = pd.text if len(pd.text) <= 40 else pd.text[:37] + "..."
        if not seconds > 0:  # (NaN too)
            message = f"'{f.name}' must be a positive duration, not {seconds:g} s ({text})"
        elif not f.least <= seconds <= f.most:
            message = f"'{f.name}' must be from {f.least:g} to {f.most:g} seconds, not {seconds:g} ({text})"
        else:
            return seconds
        self.errors.append(Diagnostic("error", message, pd.span, "a param in a duration counts seconds",
                                      notes=[self.param_origin(gid, v) for gid, v in used.items()]))
        return seconds

    def param_origin(self, gid: str, value: float) -> str:
        """Where the value of param ``gid`` in a duration came from, for a note."""
        e = self.linked.params[gid].expr
        if e.file.startswith("<--param"):
            where = f"from {e.file[1:-1]}"
        elif self.linked.params[gid].overridden:
            where = f"given at {e.file}:{e.line}:{e.col}"
        else:
            where = f"as written at {e.file}:{e.line}:{e.col}"
        return f"{gid} = {value:g}, {where}"

    def seconds(self, n: A.Node, seen: set, used: dict) -> float | None:
        """The value of a resolved duration expression; None (and an error) if it is not
        one that can be worked out when the spec compiles.  ``used`` gets each param's value."""
        if isinstance(n, A.Lit) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            return float(n.value) if abs(n.value) < 1e300 else math.inf  # past any bound: too long
        if isinstance(n, A.Name) and n.ref is not None and n.ref[0] == "param":
            gid = n.ref[1]
            if gid in seen:
                self.error(f"param '{gid}' is defined in terms of itself", n)
                return None
            v = self.seconds(self.linked.params[gid].expr, seen | {gid}, used)
            if v is not None:
                used[gid] = v
            return v
        if isinstance(n, A.Name) and n.ref == ("const", "pi"):
            return math.pi
        if isinstance(n, A.UnOp) and n.op == "-":
            v = self.seconds(n.operand, seen, used)
            return None if v is None else -v
        if isinstance(n, A.BinOp) and n.op in ("+", "-", "*", "/"):
            a, b = self.seconds(n.left, seen, used), self.seconds(n.right, seen, used)
            if a is None or b is None:
                return None
            if n.op == "+":
                return a + b
            if n.op == "-":
                return a - b
            if n.op == "*":
                return a * b
            if b == 0:
                self.error("division by zero in a duration", n)
                return None
            return a / b
        if isinstance(n, A.Name) and n.ref is not None and n.ref[0] == "error":
            return None  # said already
        if isinstance(n, A.Name) and n.ref is not None and n.ref[0] == "rconst":
            what = f"the robot constant '{n.id}' (known only when the robot is)"
        elif isinstance(n, A.Call):
            what = f"a call of '{n.fn.id}'" if isinstance(n.fn, A.Name) else "a call"
        else:
            what = {A.If: "an if", A.Let: "a let", A.Name: f"'{getattr(n, 'id', '')}'"}.get(type(n), "this expression")
        self.error(f"a duration is worked out when the spec compiles, from numbers, params and + - * /: "
                   f"not {what}", n, "give it a param of its own, in seconds")
        return None

    def signal_name(self, name: str, span: Span, scope: Scope) -> str | None:
        """Resolve a name written where a form expects a signal (``fold: position``)."""
        parts = name.split(".")
        entry = scope.names.get(name) if len(parts) > 1 else None  # an input declared with a dot
        if entry is None:
            entry = self.lookup(parts[0], scope)
            for part in parts[1:]:
                if entry is None:
                    break
                entry = self.member(entry, part)
        if entry is not None and entry[0] == "robot_input":
            robot, sensor, _ = entry[1]
            return self.linked.robot_input(robot, sensor, span, scope)
        if entry is not None and entry[0] == "host_input":
            return self.host_input(entry[1], span)
        if entry is not None and entry[0] == "node":
            return entry[1]
        if entry is None:
            self.error(f"unknown signal '{name}'", span, self.suggest(parts[0], scope))
        elif entry[0] == "host":
            self.error(f"'{name}' is a group of host inputs, not a signal", span,
                       "name one of them: " + ", ".join(h for h in HOST_INPUTS if h.startswith(name + ".")))
        else:
            self.error(f"'{name}' is a {entry[0]}, not a signal", span)
        return None

    # ---- lookup -------------------------------------------------------------
    def lookup(self, name: str, scope: Scope):
        entry = scope.names.get(name)
        if entry is not None:
            return entry
        if name in ROBOT_INPUTS and scope.robot is not False:
            return ("robot_input", (scope.robot, name, scope))
        if name in ROBOT_CONSTANTS and scope.robot is not False:
            return ("robot_const", (scope.robot or "", name))
        if name in HOST_GROUPS:
            return ("host", name)
        return None

    def member(self, entry, part: str):
        kind, target = entry
        if kind == "ns":
            return self.lookup(part, target) if part in target.names else None
        if kind == "robot":
            if part in ROBOT_CONSTANTS:
                return ("robot_const", (target, part))
            return ("robot_input", (target, part, None)) if part in ROBOT_INPUTS else None
        if kind == "host":
            return ("host_input", f"{target}.{part}") if f"{target}.{part}" in HOST_INPUTS else None
        return None

    def host_input(self, name: str, span: Span) -> str | None:
        """The node of host input ``name``; an error when a module's signal has taken its id."""
        gid = self.linked.host_input(name, span, self.linked.root_scope)
        if gid is None:
            self.error(f"the host input '{name}' has the name of a module's signal", span,
                       f"import that module under another name than '{name.split('.')[0]}'")
        return gid

    def suggest(self, name: str, scope: Scope, ctx: _Ctx | None = None) -> str | None:
        pool = set(scope.names) | set(BY_NAME) | set(CONSTANTS) | set(HOST_GROUPS)
        if scope.robot is not False:
            pool |= set(ROBOT_INPUTS) | set(ROBOT_CONSTANTS)
        if ctx is not None:
            pool |= set(ctx.locals)
        hint = did_you_mean(name, pool)
        if hint is None and scope.robot is False and (name in ROBOT_INPUTS or name in ROBOT_CONSTANTS):
            robots = [r for r in (self.linked.root.robots or {})]
            if robots:
                hint = f"this spec names its robots: write {robots[0]}.{name}"
        return hint

    # ---- expressions --------------------------------------------------------
    def expr(self, n: A.Node, scope: Scope, ctx: _Ctx, d: Deps) -> A.Node:
        if isinstance(n, A.Name):
            return self.name(n, scope, ctx, d)
        if isinstance(n, A.Field):
            q = self.qualified(n, scope, ctx)
            if q is not None:
                name, entry, rest = q
                result = self.name(name, scope, ctx, d, entry=entry)
                for part in rest:  # r1.wheels.left: the rest is field access on the value
                    result = A.Field(result, part, line=n.line, col=n.col, end_line=n.end_line, end_col=n.end_col, file=n.file)
                return result
            n.obj = self.expr(n.obj, scope, ctx, d)
            return n
        if isinstance(n, A.Lambda):
            inner = _Ctx(ctx.what, ctx.nodes, ctx.self_gid, dict(ctx.locals))
            for p in n.params:
                self.bind(p, inner)
            n.body = self.expr(n.body, scope, inner, d)
            return n
        if isinstance(n, A.Let):
            inner = _Ctx(ctx.what, ctx.nodes, ctx.self_gid, dict(ctx.locals))
            new = []
            for pat, e in n.bindings:
                e = self.expr(e, scope, inner, d)  # sequential: later bindings see earlier ones
                self.bind(pat, inner)
                new.append((pat, e))
            n.bindings = new
            n.body = self.expr(n.body, scope, inner, d)
            return n
        if isinstance(n, A.Call):
            if isinstance(n.fn, A.Tag):
                if n.fn.name != "Just":
                    self.error(f"'{n.fn.name}' is a tag and cannot be called", n.fn,
                               "only Just(x) takes an argument; tags are plain values")
                n.args = [self.expr(a, scope, ctx, d) for a in n.args]
                return n
            n.fn = self.expr(n.fn, scope, ctx, d)
            n.args = [self.expr(a, scope, ctx, d) for a in n.args]
            return n
        for attr in ("obj", "index", "lo", "hi", "cond", "then", "other", "left", "right", "operand", "base"):
            sub = getattr(n, attr, None)
            if isinstance(sub, A.Node):
                setattr(n, attr, self.expr(sub, scope, ctx, d))
        if isinstance(n, (A.Record, A.Update)):
            n.fields = [(k, self.expr(v, scope, ctx, d)) for k, v in n.fields]
        if isinstance(n, (A.TupleExpr, A.ListExpr)):
            n.items = [self.expr(v, scope, ctx, d) for v in n.items]
        return n

    def bind(self, p: A.Node, ctx: _Ctx) -> None:
        if isinstance(p, A.PName):
            p.var = f"l{next(self.vars)}"
            ctx.locals[p.name] = p.var
        elif isinstance(p, A.PTuple):
            for item in p.items:
                self.bind(item, ctx)

    def qualified(self, n: A.Field, scope: Scope, ctx: _Ctx):
        """``r1.infrared`` or ``avoid.turn`` written as field access: (Name, entry, rest) or None."""
        chain = []
        cur: A.Node = n
        while isinstance(cur, A.Field):
            chain.append(cur.name)
            cur = cur.obj
        if not isinstance(cur, A.Name) or cur.id in ctx.locals:
            return None
        chain.reverse()
        for k in range(len(chain), 0, -1):  # an input declared with a dot (keys.space), longest first
            text = ".".join([cur.id, *chain[:k]])
            entry = scope.names.get(text)
            if entry is not None and entry[0] == "node":
                name = A.Name(text, line=cur.line, col=cur.col, end_line=n.end_line, end_col=n.end_col, file=n.file)
                return name, entry, chain[k:]
        entry = self.lookup(cur.id, scope)
        if entry is None or entry[0] not in ("ns", "robot", "host"):
            return None
        text = cur.id
        used = 0
        while used < len(chain) and entry[0] in ("ns", "robot", "host"):
            part = chain[used]
            nxt = self.member(entry, part)
            if nxt is None:
                if entry[0] == "host":
                    known = [h for h in HOST_INPUTS if h.startswith(text + ".")]
                    self.error(f"unknown host input '{text}.{part}'", n,
                               did_you_mean(f"{text}.{part}", known) or "host inputs: " + ", ".join(HOST_INPUTS))
                else:
                    what = "robot" if entry[0] == "robot" else "module"
                    pool = list(ROBOT_INPUTS) + list(ROBOT_CONSTANTS) if entry[0] == "robot" else list(entry[1].names)
                    self.error(f"{what} '{text}' has no '{part}'", n, did_you_mean(part, pool))
                entry = ("error", None)
                break
            text += "." + part
            entry = nxt
            used += 1
        name = A.Name(text, line=cur.line, col=cur.col, end_line=n.end_line, end_col=n.end_col, file=n.file)
        return name, entry, chain[used:] if entry[0] != "error" else []

    def name(self, n: A.Name, scope: Scope, ctx: _Ctx, d: Deps, entry=None) -> A.Node:
        if entry is None:
            if n.id in ctx.locals:
                n.ref = ("local", ctx.locals[n.id])
                return n
            if ctx.self_gid is not None and n.id == ctx.self_gid.rsplit(".", 1)[-1]:
                n.ref = ("self", ctx.self_gid)
                return n
            entry = self.lookup(n.id, scope)
        if entry is not None and entry[0] == "error":
            return n
        if entry is None:
            if n.id in CONSTANTS:
                n.ref = ("const", n.id)
                return n
            if n.id in BY_NAME:
                n.ref = ("builtin", n.id)
                return n
            self.error(f"unknown name '{n.id}'", n, self.suggest(n.id, scope, ctx))
            n.ref = ("error", n.id)
            return n
        kind, target = entry
        if kind == "robot_input":
            robot, sensor, _ = target
            gid = self.linked.robot_input(robot, sensor, span_of(n), scope)
            kind, target = "node", gid
        elif kind == "robot_const":
            self.linked.constants.add(target)
            n.ref = ("rconst", target)
            return n
        elif kind == "host_input":
            gid = self.host_input(target, span_of(n))
            if gid is None:
                n.ref = ("error", n.id)
                return n
            kind, target = "node", gid
        if kind == "node":
            if ctx.nodes is None:
                self.error(f"{ctx.what} cannot read the signal '{n.id}'", n,
                           "params and functions are constants; pass the signal's value as an argument" if ctx.what == "a function"
                           else "it is worked out when the spec compiles: write seconds, or a param" if ctx.what == "a duration"
                           else "params, inits and functions are computed before any signal exists")
                n.ref = ("error", n.id)
                return n
            (d.triggers if ctx.nodes == "trigger" else d.reads).append((target, span_of(n)))
            n.ref = ("node", target)
            n.id = target
            return n
        if kind == "param":
            d.params.add(target)
            n.ref = ("param", target)
            return n
        if kind == "func":
            d.funcs.add(target)
            n.ref = ("func", target)
            return n
        what = {"ns": "a module", "robot": "a robot", "host": "a group of host inputs"}[kind]
        hint = {"ns": f"name one of its signals: {n.id}.something",
                "robot": f"name one of its sensors, e.g. {n.id}.infrared",
                "host": "name one of them: " + ", ".join(h for h in HOST_INPUTS if h.startswith(n.id + "."))}[kind]
        self.error(f"'{n.id}' is {what}, not a value", n, hint)
        n.ref = ("error", n.id)
        return n


def resolve(linked: Linked) -> dict[str, Deps]:
    """Resolve every expression of ``linked`` in place; return each definition's dependencies."""
    return Resolver(linked).run()
