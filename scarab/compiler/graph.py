"""Pass 6: the dependency graph (networkx), cycle detection, and a stable order.

Edges point from a dependency to the signal that uses it, for triggers and reads
alike (both must be computed first).  A fold reading its own previous value is not
an edge.  A cycle is an error that lists the cycle in order; the order of evaluation
is the lexicographically smallest topological order, so it never depends on dict or
set iteration.
"""
from __future__ import annotations

import networkx as nx

from .diagnostics import Diagnostic, Span, SpecError
from .link import Linked
from .resolve import Deps


def _cycle_error(g: nx.DiGraph, cycle: list[str], what: str, hint: str) -> Diagnostic:
    # rotate so the report starts at the smallest name: stable text for the same cycle
    i = cycle.index(min(cycle))
    cycle = cycle[i:] + cycle[:i]
    names = [c.split(":", 1)[1] if c.startswith(("param:", "func:", "output:")) else c for c in cycle]
    chain = " -> ".join(names + [names[0]])
    notes = []
    first_span = None
    for a, b in zip(cycle, cycle[1:] + cycle[:1]):
        span: Span | None = g.edges[b, a].get("span") if g.has_edge(b, a) else None
        if span is not None:
            first_span = first_span or span
            notes.append(f"'{names[cycle.index(a)]}' reads '{names[cycle.index(b)]}' at {span}")
    return Diagnostic("error", f"{what} in a cycle: {chain}", first_span, hint, notes=notes)


def order_graph(edges: dict[str, list[tuple[str, Span]]], nodes: list[str], what, hint: str | None,
                sources) -> tuple[nx.DiGraph, list[str]]:
    """Build a graph from ``edges`` (node -> dependencies); raise on a cycle; return (graph, order).

    ``what`` and ``hint`` say what a cycle is; ``what`` may be a function of the cycle's
    nodes returning both.
    """
    g = nx.DiGraph()
    g.add_nodes_from(nodes)
    for node, ds in edges.items():
        for dep, span in ds:
            if not g.has_edge(dep, node):
                g.add_edge(dep, node, span=span)
    errors = []
    for comp in sorted((sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1 or g.has_edge(next(iter(c)), next(iter(c)))), key=lambda c: c[0]):
        sub = g.subgraph(comp)
        cyc = nx.find_cycle(sub, source=comp[0])
        # find_cycle gives dependency -> user edges; present it as "user reads dependency"
        users = [u for u, _ in cyc]
        users.reverse()
        words = what(users) if callable(what) else (what, hint)
        errors.append(_cycle_error(g, users, *words))
    if errors:
        raise SpecError(errors, sources)
    return g, list(nx.lexicographical_topological_sort(g))


def _param_or_function_cycle(cycle: list[str]) -> tuple[str, str]:
    if all(c.startswith("func:") for c in cycle):
        return ("functions call each other",
                "recursion is not allowed, so every tick terminates: use map, filter, fold or range")
    if all(c.startswith("param:") for c in cycle):
        return "params depend on each other", "give one of them a value that does not mention the others"
    return "params and functions depend on each other", "give the param a value that does not call the function"


def build_graphs(linked: Linked, deps: dict[str, Deps]):
    """Check params, functions and signals for cycles; return the signal graph and the
    orders: signals, params, functions, and params and functions together.

    Params and functions are ordered together: a param may call a function that reads
    another param, which must then be computed (and typed) first.
    """
    src = linked.sources
    pf_edges: dict[str, list[tuple[str, Span]]] = {}
    for kind, table in (("param", linked.params), ("func", linked.functions)):
        for g, info in table.items():
            d = deps.get(f"{kind}:{g}", Deps())
            pf_edges[f"{kind}:{g}"] = (
                [(f"param:{p}", _use_span(info.expr, ("param", p)) or info.span) for p in sorted(d.params)]
                + [(f"func:{f}", _use_span(info.expr, ("func", f)) or info.span) for f in sorted(d.funcs)])
    _, pf_order = order_graph(pf_edges, list(pf_edges), _param_or_function_cycle, None, src)
    p_order = [g[len("param:"):] for g in pf_order if g.startswith("param:")]
    f_order = [g[len("func:"):] for g in pf_order if g.startswith("func:")]
    n_edges = {g: list(deps[g].triggers) + list(deps[g].reads) for g in linked.nodes}
    graph, order = order_graph(n_edges, list(linked.nodes), "signals depend on each other",
                               "break the cycle with 'prev' (the previous value of a signal) or keep state in a 'fold'", src)
    return graph, order, p_order, f_order, pf_order


def _use_span(expr, ref: tuple[str, str]) -> Span | None:
    from ..dsl import ast as A
    from .resolve import span_of

    for n in A.walk(expr):
        if isinstance(n, A.Name) and n.ref == ref:
            return span_of(n)
    return None
