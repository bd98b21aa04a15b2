"""The init pass and the event functions: the firing-mask bookkeeping around the forms' code.

What a node computes is its form's (``scarab.forms``: ``init``, ``begin``, ``update``);
this module decides *when*: which nodes an event updates, in plan order, which of them
fired, and what a node that does not fire leaves behind.  The forms write through a
:class:`NodeCode` (setup, init) or an :class:`EventCode` (events).

Firing is decided at generation time where it can be.  A node that may not fire (it
may fail, or its form ``may_not_fire``: keep_if, drop_repeats, sync) owns one bit of
the local ``bad``, set when it does not fire; every other node fires when one of its
triggers fired, so its firing is a mask: it fired unless all the bits of the mask are
set.  On the path where nothing fails, no flag is written.  A source that may not fire
in its own event (``async``, whose result may be a failure) owns a bit the same way.

Besides firing, each event knows when a node's code *ran* (its update, or its own
event's start), as the same kind of mask: a form over signals it ``observes``
(``pending``) is updated whenever their code ran, whether they fired or not.
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

from ...forms import FORMS
from .check import PlanError
from .expr import ExprWriter, Writer, count_reads, may_raise, nodes_read


def _bits(m: int) -> str:
    """A mask as Python text: in hex past 64 bits (a long decimal takes quadratic time to read and write)."""
    return str(m) if m < 1 << 64 else hex(m)


def fires(m: "bool | int") -> str:
    """Python for "fired" given a firing mask."""
    if m is True:
        return "True"
    if m & (m - 1) == 0:  # one bit
        return f"not bad & {_bits(m)}"
    return f"bad & {_bits(m)} != {_bits(m)}"


@contextmanager
def guarded(w: Writer, risky: bool, node: int, on_error: list[str] | None = None) -> Iterator[None]:
    """What is written inside, in a try/except reporting a fault of ``node`` when ``risky``."""
    if not risky:
        yield
        return
    w("try:")
    w.depth += 1
    yield
    w.depth -= 1
    w("except Exception as exc:")
    w.depth += 1
    w(f"fault({node}, exc, now)")
    for ln in on_error or []:
        w(ln)
    w.depth -= 1


def guard(w: Writer, exprs: list, lines: list[str], node: int, on_error: list[str] | None = None) -> None:
    """Write ``lines``; wrapped in try/except reporting a fault of ``node`` when any of ``exprs`` can fail."""
    with guarded(w, any(may_raise(e) for e in exprs), node, on_error):
        for ln in lines:
            w(ln)


class NodeCode:
    """What a form's ``setup`` and ``init`` hooks write with: one node, checked expressions.

    ``code(line)`` writes a line; ``V``, ``S`` and ``j`` are the node's value, its state
    and its id; ``zero`` the lines that give it its type's zero (after a failed init).
    """

    def __init__(self, w: Writer, E: ExprWriter, n: dict, zero: list[str] | None = None):
        self.w, self.E, self.n = w, E, n
        self.j: int = n["id"]
        self.V, self.S = f"V[{self.j}]", f"S[{self.j}]"
        self.zero = zero or []

    def __call__(self, line: str) -> None:
        self.w(line)

    @contextmanager
    def indented(self) -> Iterator[None]:
        self.w.depth += 1
        try:
            yield
        finally:
            self.w.depth -= 1

    def expr(self, e) -> str:
        """The Python text of an IR expression (checked, except in ``fast``)."""
        return self.E(e)

    def node(self, t: int) -> str:
        """The Python text of node ``t``'s current value."""
        return self.E(["node", t])

    def guard(self, exprs: list, lines: list[str], on_error: list[str] | None = None) -> None:
        """``lines``, reporting a fault of this node and running ``on_error`` if any of ``exprs`` fails."""
        guard(self.w, exprs, lines, self.j, on_error)

    nodes_read = staticmethod(nodes_read)

    def pure_function(self, name: str, e) -> list[int]:
        """Write ``def name(x3, x5): return e`` in checked form, over the nodes ``e`` reads; return them.

        The function reads no state: its arguments are the values of those nodes, in
        the order returned (an ``async`` computation runs it off the tick).  It has the
        work of a tick of its own (``limits.TICK_WORK``), whatever the tick before it did.
        """
        reads = nodes_read(e)
        loc, self.E.loc = self.E.loc, {k: f"x{k}" for k in reads}
        try:
            body = self.expr(e)
        finally:
            self.E.loc = loc
        self(f"def {name}({', '.join(f'x{k}' for k in reads)}):")
        if self.E.work:
            self(f"    {self.E.rt('tick')}()")
        self(f"    return {body}")
        return reads

    def set_value(self, e, or_copy_of: int | None = None) -> None:
        """``V = e`` (its zero if ``e`` fails); with ``e`` None, the value of node ``or_copy_of``."""
        if e is None:
            self(f"{self.V} = V[{or_copy_of}]")
        else:
            self.guard([e], [f"{self.V} = {self.expr(e)}"], self.zero)


class EventCode(NodeCode):
    """What a form's ``begin`` and ``update`` hooks write with, in one event function.

    ``v`` is the local that holds the node's value after its code; ``miss`` the lines
    that say it did not fire (its bit, when it owns one, and ``v`` reloaded from ``V``).
    """

    def __init__(self, w: Writer, E: ExprWriter, n: dict, fire: dict, explain: dict, own: int = 0,
                 risky: bool = False):
        super().__init__(w, E, n)
        self.v = f"v{self.j}"
        self.reload = f"{self.v} = {self.V}"
        self.miss = ([f"bad |= {_bits(own)}"] if own else []) + [self.reload]
        self.risky = risky  # some expression of the node can fail
        self._fire, self._explain = fire, explain

    def fired(self, t: int) -> str | None:
        """Python for "node ``t`` fired in this event" ("True" when it surely did); None when it cannot have."""
        return fires(self._fire[t]) if t in self._fire else None

    def fast(self, e) -> str:
        """The fast form of ``e``."""
        self.E.fast = True
        try:
            return self.E(e)
        finally:
            self.E.fast = False

    may_raise = staticmethod(may_raise)

    def explain(self, e) -> None:
        """Make the checked form of ``e``, reading ``V``, this node's explainer (run after a failure)."""
        loc, self.E.loc = self.E.loc, {}
        try:
            self._explain[self.j] = self.E(e)
        finally:
            self.E.loc = loc

    def reads(self, e) -> int:
        """How many times ``e`` reads this node (a fold's step reads its previous value)."""
        return count_reads(e, self.j)

    def load(self) -> None:
        """``v = V``: later reads of the node in this event use the local."""
        self(self.reload)
        self.E.loc[self.j] = self.v

    def compute(self, e) -> None:
        """``v = e`` (fast form, as statements) and ``V = v``, guarded when the node is risky."""
        if self.risky:
            self.explain(e)
        with guarded(self.w, self.risky, self.j, self.miss):
            self.E.fast = True
            self.E.stmts(self.w, e, self.v)
            self.E.fast = False
            self(f"{self.V} = {self.v}")

    def fire_if_changed(self, text: str) -> None:
        """``v = V = text`` when it differs from the node's value; else the node does not fire."""
        self(f"if {text} != {self.V}:")
        self(f"    {self.v} = {self.V} = {text}")
        self("else:")
        for ln in self.miss:
            self(f"    {ln}")

    def take(self, text: str) -> None:
        """Start a timer's event with the value of ``text``: no output when it is ``MISSING`` (nothing happened)."""
        self(f"{self.v} = {text}")
        self(f"if {self.v} is MISSING:")
        self("    return ()")
        self(f"{self.V} = {self.v}")


def write_init(w: Writer, E: ExprWriter, nodes: list[dict], only: "set[int] | None" = None,
               fname: str = "init") -> None:
    """The init pass, checked: runs once, so its errors come in words straight away.

    With ``only``, the init of those nodes alone, in plan order (the nodes a swap starts).
    """
    E.fast, E.loc = False, {}
    w(f"def {fname}(now):")
    w.depth += 1
    w(f"{E.rt('tick')}()" if E.work else "pass")
    for n in nodes:
        if only is not None and n["id"] not in only:
            continue
        zero = [f"V[{n['id']}] = {E(n['zero'])}"] if "zero" in n else []
        FORMS[n["kind"]].init(NodeCode(w, E, n, zero), n)
    w.depth -= 1


def write_setup(w: Writer, E: ExprWriter, nodes: list[dict]) -> None:
    """The helpers the nodes' code calls (a switch's stage function), before the init pass."""
    for n in nodes:
        E.fast, E.loc = False, {}
        FORMS[n["kind"]].setup(NodeCode(w, E, n), n)


class _Firing:
    """The firing bookkeeping of one event function: who fired, and the bits of ``bad``.

    ``roots`` fire whatever their triggers did, ``given`` have fired before the function
    runs (a swap tick: the nodes it recomputes, the nodes the swap started).
    """

    def __init__(self, start: bool, roots: "frozenset[int]" = frozenset(), given: "frozenset[int]" = frozenset()):
        self.start = start  # the start tick: nodes with no trigger fire in it
        self.fire: dict[int, "bool | int"] = dict.fromkeys(given, True)  # node -> True (fired) or a mask
        self.ran: dict[int, "bool | int"] = dict.fromkeys(given, True)  # node -> when its code ran, the same way
        self.roots = roots
        self.bits = 0

    def bit(self) -> int:
        """A new bit of ``bad``."""
        own = 1 << self.bits
        self.bits += 1
        return own

    def mask(self, n: dict) -> "bool | int | None":
        """When node ``n`` is to be updated: True, a mask of its triggers' bits, or None (never)."""
        over = FORMS[n["kind"]].over
        watched = set(n.get("over", ())) if over is not None and over.observes else ()
        trig = [(self.ran if t in watched else self.fire)[t] for t in n["triggers"]
                if t in (self.ran if t in watched else self.fire)]
        if self.start and not n["triggers"] or n["id"] in self.roots:
            return True
        if not trig:
            return None
        if any(m is True for m in trig):
            return True
        cond = 0
        for m in trig:
            cond |= m
        return cond

    def decide(self, j: int, cond: "bool | int", form, risky: bool) -> int:
        """Record how node ``j`` fires; return its own bit when that is decided at run time (else 0)."""
        self.ran[j] = cond
        if form.deferred:  # a deferred node fires in its own events only
            return 0
        if form.may_not_fire or risky:
            self.fire[j] = own = self.bit()
            return own
        self.fire[j] = cond
        return 0


def write_event(w: Writer, E: ExprWriter, nodes: list[dict], src: int | None, reach: list[int], fname: str,
                explain: dict[int, str], swap: "tuple[frozenset[int], frozenset[int]] | None" = None) -> str:
    """One event function: update the reachable nodes in plan order, return the outputs that fired.

    Values computed in the event live in Python locals (``v3``) as well as in ``V``; a
    node that may fail gets a try block whose except reports the fault and reloads the
    local from ``V``, so the rest of the event reads the node's last value.  With
    ``swap`` (roots, given) and no ``src``, it is a swap tick (``_Firing``).
    """
    firing = _Firing(src is None) if swap is None else _Firing(False, *swap)
    source = FORMS[nodes[src]["kind"]] if src is not None else None
    if source is not None and not source.can("begin"):
        raise PlanError(f"invalid plan: node {src} is not an event source")
    w(f"def {fname}(v{src}, now):" if source is not None and source.source == "input" else f"def {fname}(now):")
    w.depth += 1
    if E.work:
        w(f"{E.rt('tick')}()")  # a new tick: the built-ins' work is counted from here
    E.loc = {}
    saved, w.lines = w.lines, []  # the nodes' code: ``bad = 0`` goes before it when a bit is used
    if source is not None:
        own = firing.bit() if source.may_not_fire else 0
        source.begin(EventCode(w, E, nodes[src], firing.fire, explain, own), nodes[src])
        E.loc[src] = f"v{src}"
        firing.fire[src] = own or True
        firing.ran[src] = True
    out: list[tuple[int, str]] = []  # the outputs that may fire, (node, name)
    for j in reach:
        n = nodes[j]
        cond = firing.mask(n)
        if cond is None:
            continue
        form = FORMS[n["kind"]]
        if not form.can("update"):
            raise PlanError(f"invalid plan: node kind {n['kind']!r} cannot be updated")
        risky = any(may_raise(e) for e in n.get("exprs", {}).values())
        own = firing.decide(j, cond, form, risky)
        node = EventCode(w, E, n, firing.fire, explain, own, risky)
        if cond is not True:
            w(f"if {fires(cond)}:")
            w.depth += 1
        form.update(node, n)
        returned = False
        if form.emits and cond is not True and not own and j == reach[-1] and not out:
            # the usual last node: the event's only output, firing with its triggers
            w(f"return (({E.lit(n['output'])}, {node.v}),)")
            returned = True
        if cond is not True:
            w.depth -= 1
            if not form.deferred and not returned:
                w("else:")
                for ln in node.miss:
                    w(f"    {ln}")
        if not form.deferred:
            E.loc[j] = node.v
        if form.emits and j in firing.fire and not returned:
            out.append((j, n["output"]))
    code, w.lines = w.lines, saved
    if firing.bits:
        w("bad = 0")
    w.lines.extend(code)
    _write_return(w, E, out, firing.fire)
    w.depth -= 1
    E.loc = {}
    return fname


def _write_return(w: Writer, E: ExprWriter, out: list[tuple[int, str]], fire: dict) -> None:
    """Return the outputs that fired, as ``(name, value)`` pairs."""
    items = [(fires(fire[j]), f"({E.lit(name)}, {E(['node', j])})") for j, name in out]
    if not out:
        w("return ()")
    elif all(f == "True" for f, _ in items):
        w("return (" + "".join(text + ", " for _, text in items) + ")")
    elif len(items) == 1:
        w(f"return ({items[0][1]},) if {items[0][0]} else ()")
    else:
        w("o = []")
        for f, text in items:
            w((f"if {f}: " if f != "True" else "") + f"o.append({text})")
        w("return o")


def write_function(w: Writer, E: ExprWriter, name: str, f: dict) -> None:
    """A user function, as a Python function (in the writer's current mode)."""
    names, tuples = E.params(f["params"], "function parameter")
    w(f"def {name}({', '.join(names)}):")
    w.depth += 1
    for pat, t in tuples:
        w(f"{E.pat_target(pat)} = {t}")
    E.stmts(w, f["body"], None)
    w.depth -= 1
