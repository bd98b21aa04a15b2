"""Turn a plan into Python source: generated names, repr literals, allow-listed calls.

Split by job: ``check`` validates the plan's shape (``PlanError``, ``plan_digest``),
``expr`` writes expressions (checked and fast forms), ``events`` writes the init pass
and the event functions around the forms' own code (``scarab.forms``).  A plan read
from a file (a recording, a cached build) cannot smuggle code in: identifiers are
generated (``V[3]``, ``v3``, ``l7``, ``u2``, ``c0``, ``r_sqrt``), every literal is written
with ``repr`` after its type is checked, and every call goes to a function of the
built-in table (``scarab.runtime.builtins.RT``).  A plan of the wrong shape is a
``PlanError``, whatever part of it is wrong.

How the code is made fast (fast and checked forms, explainers, locals, firing masks)
is described in ``docs/design.md``.
"""
from __future__ import annotations

from .check import PlanError, check, check_node, plan_digest, plan_intact
from .events import write_event, write_function, write_init, write_setup
from .expr import ExprWriter, Writer, form_of, is_const, may_raise, uses_work

__all__ = ["generate", "PlanError", "plan_digest", "plan_intact", "may_raise"]


def generate(plan: dict, swap=None) -> str:
    """The Python source of a plan: a ``build(V, S, K, RT, fault, sched, MISSING, state, request, Q)``
    function that computes the params and returns ``(init, events, explainers)``.

    ``Q`` holds the values of the robot constants the plan reads, in the order of its
    ``constants`` (``q0``, ``q1``... in the code).  With ``swap`` (a
    ``scarab.runtime.swap.Diff`` from the running plan to this one), ``events`` also holds
    ``"swap_init"``, the init of the nodes the swap starts, and ``"swap"``, the swap tick
    (docs/reload.md).
    """
    try:
        return _generate(plan, swap)
    except PlanError:
        raise
    except (KeyError, IndexError, TypeError, AttributeError, ValueError) as exc:
        # a field missing or of the wrong type somewhere: not a plan this runtime made
        raise PlanError(f"invalid plan: {exc.__class__.__name__}: {exc}") from None
    except RecursionError:  # deeper than any plan the compiler makes (limits.JSON_DEPTH)
        raise PlanError("invalid plan: its expressions nest too deeply") from None


def _generate(plan: dict, swap) -> str:
    nodes = plan["nodes"]
    check(isinstance(nodes, list), "nodes")
    for i, n in enumerate(nodes):
        check_node(n, i, len(nodes))
    check(isinstance(plan["params"], list) and isinstance(plan["functions"], list), "params and functions")
    consts = plan.get("constants", [])
    check(isinstance(consts, list), "constants")
    E = ExprWriter(len(nodes), len(plan["params"]), plan["functions"], len(consts))
    E.work = uses_work(plan["nodes"]) or uses_work(plan["functions"]) or uses_work(plan["params"])
    for i, p in enumerate(plan["params"]):
        if is_const(p["expr"], []) and form_of(p["expr"]) in ("lit", "un"):
            E.param_text[i] = E(p["expr"])
    w = Writer()
    body: list[str] = []
    w.lines = body
    # user functions: the fast form, and its checked twin for the init pass and explainers
    for i, f in enumerate(plan["functions"]):
        E.fast = True
        write_function(w, E, f"u{i}", f)
        E.fast = False
        write_function(w, E, f"s_u{i}", f)
    # params, in dependency order, as closure variables of the generated functions
    if E.work:
        w(f"{E.rt('tick')}()")
    for i, p in enumerate(plan["params"]):
        if E.param_text[i] is None:
            w(f"k{i} = {E(p['expr'])}")
        w(f"K[{i}] = {E(['param', i])}")
    write_setup(w, E, nodes)
    write_init(w, E, nodes)
    explain: dict[int, str] = {}
    events = {}
    for src, reach in sorted(plan["reach"].items(), key=lambda kv: (kv[0] != "start", kv[0])):
        check(isinstance(reach, list) and all(isinstance(r, int) and 0 <= r < len(nodes) for r in reach), "reach")
        if src == "start":
            events["start"] = write_event(w, E, nodes, None, reach, "ev_start", explain)
        else:
            check(src.isdigit() and int(src) < len(nodes), "reach")
            sid = int(src)
            events[sid] = write_event(w, E, nodes, sid, reach, f"ev_{sid}", explain)
    if swap is not None:
        for ids in (swap.started, swap.reach, swap.roots, swap.given):
            check(all(isinstance(j, int) and 0 <= j < len(nodes) for j in ids), "swap")
        write_init(w, E, nodes, set(swap.started), "init_swap")
        events["swap_init"] = "init_swap"
        events["swap"] = write_event(w, E, nodes, None, sorted(swap.reach), "ev_swap", explain,
                                     (frozenset(swap.roots), frozenset(swap.given)))
    for j in sorted(explain):
        w(f"def why{j}():")
        w(f"    return {explain[j]}")
    table = ", ".join(f"{k!r}: {v}" for k, v in events.items())
    whys = ", ".join(f"{j!r}: why{j}" for j in sorted(explain))
    w(f"return init, {{{table}}}, {{{whys}}}")
    head = ["def build(V, S, K, RT, fault, sched, MISSING, state, request, Q):"]
    head += [f"    q{i} = Q[{i}]" for i in range(len(consts))]
    for name in sorted(E.rt_used):
        head.append(f"    r_{name} = RT[{name!r}]")
    for text, name in E.consts.items():
        head.append(f"    {name} = {text}")
    return "\n".join(head + body) + "\n"
