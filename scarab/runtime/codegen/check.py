"""Plan validation: what of a plan is written into code as other than a checked expression.

A plan read from a file (a recording, ``scarab build``) may have been edited.  Before
any text is written, every node's shape is checked here (its kind, its node
references, the options its form writes into code); expressions are checked as they
are written (``expr``).  Anything wrong is a ``PlanError``.
"""
from __future__ import annotations

import json

from ...errors import ScarabError
from ...forms import FORMS
from ..digest import sha256


class PlanError(ScarabError, ValueError):
    """The plan is not one this runtime can run (corrupt, or from another version)."""


def plan_digest(plan: dict) -> str:
    """SHA-256 of the plan's canonical JSON, its own ``digest`` left out.

    The compiler writes it into every plan; ``Program`` refuses a plan whose content
    no longer matches it (a plan edited or damaged after it was compiled), which a
    type error deep in an expression would otherwise show only while the robot runs.
    """
    body = {k: v for k, v in plan.items() if k != "digest"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return sha256(text.encode("ascii")).hexdigest()


def plan_intact(plan: dict) -> bool:
    """Whether the plan's content still matches its ``digest`` (False for any plan that
    cannot be hashed: not JSON-able data)."""
    try:
        return plan.get("digest") == plan_digest(plan)
    except (TypeError, ValueError, RecursionError):
        return False


def check(cond: bool, what: str) -> None:
    """Refuse the plan unless ``cond``."""
    if not cond:
        raise PlanError(f"invalid plan: {what}")


def check_node(n, i: int, count: int) -> None:
    """A node's shape: its id, kind and node references, then what its form writes into code."""
    check(isinstance(n, dict) and n.get("id") == i, "node ids")
    kind = n.get("kind")
    check(kind in FORMS, f"node {i}: kind {kind!r}")
    for key in ("over", "triggers", "reads"):
        refs = n.get(key, [])
        check(isinstance(refs, list) and all(isinstance(r, int) and not isinstance(r, bool) and 0 <= r < count
                                             for r in refs), f"node {i}: {key}")
    form = FORMS[kind]
    least, most = form.over.bounds() if form.over is not None else (0, None)
    over = n.get("over", [])
    check(len(over) >= least and (most is None or len(over) <= most), f"node {i}: over")
    check(isinstance(n.get("exprs", {}), dict), f"node {i}: exprs")
    check(isinstance(n.get("opts", {}), dict), f"node {i}: opts")
    form.check(n, i, check)
