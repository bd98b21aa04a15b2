"""A plan made runnable: generated Python, node values, and the program's own timers.

``Program(plan)`` checks and compiles the plan's IR into Python (see ``codegen``), runs
the init pass (every signal gets its initial value) and then offers the interface
the engine drives: ``start``, ``push``, ``next_due`` and ``fire_due``.

A swap of plans during a run is two steps.  ``old.successor(plan)`` prepares the new
program in any thread: the diff of the two plans (``swap.diff``), and code for the
nodes the swap starts and for its swap tick.  ``new.take_over(old, now)``, on the
engine's thread between two events, carries the state over (each form's ``carry``
hook), starts the new nodes and runs the swap tick.  It never changes ``old``, so a
swap that fails leaves the old program as it was.  docs/reload.md says what is kept.

Async signals (``asyncs``) ask for their computation through ``on_request``; an
executor (``executor.py``) runs it off the tick and its result comes back as an input
event of the signal.  ``follow`` reports every step the program takes, so a worker
process can take the same steps on a program of its own (and hold the same values).
"""
from __future__ import annotations

import heapq
import warnings
from typing import Any, Callable, Mapping

from .. import robots
from ..errors import ScarabError
from ..forms import FORMS, MISSING, STATE
from ..forms.base import Carry
from ..robots.constants import CONSTANTS, ConstantsError, bind, values
from .builtins import RT
from .codegen import PlanError, generate, plan_intact
from .engine import RuntimeFault
from .lib import EvalError, tick
from .swap import Diff, diff
from .typecheck import EventsError, check_value
from .typecheck import parse as parse_type

_SAFE_BUILTINS = {"Exception": Exception}
_UNSET = object()  # a param not computed (yet)


class ParamError(PlanError):
    """A param whose expression fails (``reason``); ``index`` and ``name`` say which."""

    def __init__(self, plan: dict, index: int, reason: str) -> None:
        p = plan["params"][index]
        self.index, self.name, self.reason = index, p.get("name"), reason
        super().__init__(f"{p.get('loc')}: param '{self.name}' cannot be computed: {reason}")


def _build(plan: dict, source: str, V: list, S: list, K: list, fault, sched, request, bound: list):
    """Run the generated ``build`` of ``source``: the params into ``K``, then (init, events, explainers)."""
    with warnings.catch_warnings():  # a plan edited by hand may index a literal: a fault when it runs
        warnings.simplefilter("ignore", SyntaxWarning)
        code = compile(source, f"<scarab plan {plan.get('spec', '?')}>", "exec")
    ns: dict[str, Any] = {"__builtins__": _SAFE_BUILTINS}
    exec(code, ns)  # the text is generated from the checked IR only, see codegen
    try:
        return ns["build"](V, S, K, RT, fault, sched, MISSING, STATE, request, bound)
    except Exception as exc:  # building runs only the params' expressions, in order
        failed = next((i for i, k in enumerate(K) if k is _UNSET), None)
        if failed is None:
            raise PlanError(f"invalid plan: building it failed: {describe(exc)}") from None
        raise ParamError(plan, failed, describe(exc)) from None


def compute_params(plan: dict) -> list:
    """The values of a plan's params (the compiler's check that each can be computed).

    Raises:
        ParamError: the first param whose expression fails.
    """
    only = {"nodes": [], "reach": {}, "params": plan["params"], "functions": plan["functions"],
            "constants": plan.get("constants", [])}
    K = [_UNSET] * len(plan["params"])
    _, bound = _bind_constants(plan, None)  # the model's figures: a profile's are known when it runs
    _build(plan, generate(only), [], [], K, None, None, None, bound)
    return K


def _text(v: Any) -> str:
    if not isinstance(v, str):
        raise TypeError(f"expected a string, got {v!r}")
    return v


def describe(exc: BaseException) -> str:
    """A runtime error in words."""
    if isinstance(exc, (EvalError, ScarabError)):  # errors of Scarab's own say themselves in words
        return str(exc)
    if isinstance(exc, ZeroDivisionError):
        return "division by zero"
    if isinstance(exc, RecursionError):
        return "the expression nests too deeply"
    if isinstance(exc, OverflowError):
        return "a number grew too large"
    if isinstance(exc, IndexError):
        return "an index is out of range"
    return f"{exc.__class__.__name__}: {exc}"


def check_intact(plan: Any) -> None:
    """Refuse a plan of another version, or one changed after it was compiled (PlanError)."""
    if not isinstance(plan, dict) or plan.get("scarab_plan") != 1:
        raise PlanError("this plan was made by another version of Scarab; compile the spec again")
    if not plan_intact(plan):
        raise PlanError("this plan was changed after it was compiled (its digest does not match); "
                        "compile the spec again (scarab build SPEC -o PLAN)")


def _bind_constants(plan: dict, given) -> tuple[dict, list]:
    """The robot constants ``plan`` reads, bound (by robot and name), and their values in plan order."""
    wanted = []
    for c in plan.get("constants", []):  # generate() found it a list
        ok = (isinstance(c, dict) and isinstance(c.get("robot"), str) and isinstance(c.get("name"), str)
              and c["name"] in CONSTANTS)
        if not ok or c.get("type") != CONSTANTS[c["name"]].type:
            raise PlanError(f"invalid plan: constant {c!r}")
        wanted.append((c["robot"], c["name"]))
    bound = bind(wanted, given, values(robots.get()))
    out = []
    for robot, name in wanted:
        who = "" if robot == "" else f" of robot '{robot}'"
        try:
            value = check_value(bound[robot][name], CONSTANTS[name].type, f"constant '{name}'{who}")
        except EventsError as exc:
            raise ConstantsError(str(exc)) from None
        bound[robot][name] = value
        out.append(value)
    return bound, out


class Program:
    """One run's state for a plan.

    Args:
        plan: the plan (a dict, as produced by the compiler or read from JSON).
        on_fault: called with a RuntimeFault whenever an expression fails; the
            signal keeps its last value and does not fire.
        swap: the diff from a running plan to this one (``successor`` gives it): the
            program can then ``take_over`` from a program of that plan.
        constants: the values of robot constants, by robot (``""``: the default robot)
            and name: ``{"": {"axle": 55.0}}``; the others are the robot model's.

    Attributes:
        asyncs: the async signals, name -> node; each is also an input (its results).
        on_request: called as ``on_request(program, node, request, args, now)`` when an
            async signal asks for its computation (``program.S[node].compute(*args)``);
            None: nobody computes (a replay takes the results from its log).  A program
            that takes over at a swap takes it over too.
        constants: the robot constants the plan reads, with the values bound, by robot
            and name (a recording writes them into its header).

    Raises:
        PlanError: the plan cannot be run.
        ConstantsError: a constant given with a value of the wrong type, or unknown.
    """

    def __init__(self, plan: dict, on_fault: Callable[[RuntimeFault], None] | None = None,
                 swap: Diff | None = None, constants: Mapping[str, Mapping[str, Any]] | None = None):
        check_intact(plan)
        self.plan = plan
        self.swap = swap
        self.source = generate(plan, swap)
        nodes = plan["nodes"]
        try:
            self.names = [_text(n["name"]) for n in nodes]
            self.locs = [_text(n["loc"]) for n in nodes]
            kinds = [_text(n["kind"]) for n in nodes]
            self.inputs = {_text(name): _text(spec["type"]) for name, spec in plan["inputs"].items()}
            input_ids = {name: spec["id"] for name, spec in plan["inputs"].items()}
        except (KeyError, TypeError, AttributeError) as exc:
            raise PlanError(f"invalid plan: {exc.__class__.__name__}: {exc}") from None
        for name, text in self.inputs.items():  # its events are checked against it
            try:
                parse_type(text)
            except ValueError as exc:
                raise PlanError(f"invalid plan: input {name!r}: {exc}") from None
        #: the robot constants the program was given (a successor gets them too)
        self.given_constants = constants
        self.constants, bound = _bind_constants(plan, constants)
        self.V: list[Any] = [None] * len(nodes)
        self.S: list[Any] = [None] * len(nodes)
        self.K: list[Any] = [_UNSET] * len(plan["params"])
        self.faults: list[RuntimeFault] = []
        self.on_fault = on_fault
        self.on_request: Callable[["Program", int, int, tuple, float], None] | None = None
        self._follow: Callable[[str, float, str | None, Any], None] | None = None
        self._heap: list[tuple[float, int, int]] = []
        self._seq = 0
        init, events, self._why = _build(plan, self.source, self.V, self.S, self.K, self._fault, self._sched,
                                         self._request, bound)
        self._swap_init, self._swap_tick = events.pop("swap_init", None), events.pop("swap", None)
        self._push = {}
        for name, i in input_ids.items():
            if not (isinstance(i, int) and i in events and FORMS[kinds[i]].source == "input"):
                raise PlanError(f"invalid plan: input {name!r} has no node of its own")
            self._push[name] = events[i]
        self.asyncs = {name: i for name, i in input_ids.items() if FORMS[kinds[i]].asynchronous}
        self._timers = {k: v for k, v in events.items() if k != "start" and FORMS[kinds[k]].source == "timer"}
        self._start = events.get("start")
        #: False when the plan has no every, delay or history: ``next_due`` is always None
        self.has_timers = bool(self._timers)
        try:
            init(0.0)  # every expression that can fail is guarded: this fails only on a bad plan
        except Exception as exc:
            raise PlanError(f"invalid plan: its init pass failed: {describe(exc)}") from None

    # ---- swapping plans ------------------------------------------------------------
    def successor(self, plan: dict) -> "Program":
        """A program for ``plan``, ready to ``take_over`` from this one; any thread (it reads plans only).

        Raises:
            PlanError: the plan cannot run; this program is untouched.
        """
        check_intact(plan)
        try:
            d = diff(self.plan, plan)
        except (KeyError, IndexError, TypeError, AttributeError) as exc:
            raise PlanError(f"invalid plan: {exc.__class__.__name__}: {exc}") from None
        # no fault handler yet: the init that runs now is not the run's (take_over sets it)
        return Program(plan, None, swap=d, constants=self.given_constants)

    def take_over(self, old: "Program", now: float) -> list:
        """Take ``old``'s state at ``now``, start the new nodes, run the swap tick; return its outputs.

        The engine's thread, between two events.  ``old`` is read, never changed.
        """
        d = self.swap
        if d is None or self._swap_tick is None:
            raise PlanError("this program was not prepared to take over from another (use successor)")
        timers: dict[int, list[tuple[float, int]]] = {}
        for due, seq, node in old._heap:
            timers.setdefault(node, []).append((due, seq))
        moved: list[tuple[float, int, int]] = []
        extra: list[tuple[float, int]] = []
        V, S, oldV, oldS, pairs = self.V, self.S, old.V, old.S, d.pairs
        for i, j in d.kept:
            mine = timers.get(i)
            pair = pairs.get(j)
            if pair is None:  # the form's carry is the default: value, state and timers as they were
                V[j], S[j] = oldV[i], oldS[i]
                if mine:
                    moved.extend((t, seq, j) for t, seq in mine)
                continue
            mine = sorted(mine or ())
            kept = FORMS[pair.new["kind"]].carry(Carry(pair, oldV[i], oldS[i], S[j], tuple(t for t, _ in mine), now))
            V[j], S[j] = kept.value, kept.state
            if kept.timers is None:
                moved.extend((t, seq, j) for t, seq in mine)
            else:
                extra.extend((t, j) for t in kept.timers)
        # the timers go on in the order they had (time, then when they were set), then the new ones
        self._heap, self._seq = [], 0
        for t, _, j in sorted(moved):
            self._sched(j, t)
        for t, j in extra:
            self._sched(j, t)
        self.faults = []
        self.on_fault = old.on_fault
        # the run's executor and follower go on with this program; a follower takes the swap as a step
        self.on_request, self._follow = old.on_request, old._follow
        if self._follow is not None:
            self._follow("swap", now, None, self.plan)
        self._swap_init(now)
        return list(self._swap_tick(now))

    def _fault(self, node: int, exc: BaseException, now: float) -> None:
        why = self._why.get(node)
        if why is not None and not isinstance(exc, EvalError):
            # the fast form failed (``xs[i]``, ``a / b``): its checked form says why in words
            tick()  # with the work of a tick of its own, so the reason is not the tick's work
            try:
                why()
            except EvalError as checked:
                exc = checked
            except Exception:
                pass
        fault = RuntimeFault(now, self.names[node], self.locs[node], describe(exc))
        self.faults.append(fault)
        if self.on_fault is not None:
            self.on_fault(fault)

    def _sched(self, node: int, due: float) -> None:
        self._seq += 1
        heapq.heappush(self._heap, (due, self._seq, node))

    def _request(self, node: int, seq: int, args: tuple, now: float) -> None:
        if self.on_request is not None:
            self.on_request(self, node, seq, args, now)

    def follow(self, step: Callable[[str, float, str | None, Any], None] | None) -> None:
        """Report every step, before it is taken, as ``step(kind, now, input, value)``.

        ``kind`` is ``"start"``, ``"input"`` (with the input's name and value),
        ``"timer"`` or ``"swap"`` (the new plan as the value, reported by the program that
        takes over).  Another program of the same plan that takes the same steps
        (``start``, ``push``, ``fire_due``, ``successor`` and ``take_over``) holds the
        same values.  Set it before the
        engine asks for the handlers (``Source.open`` is early enough).
        """
        self._follow = step

    # ---- the engine's interface ---------------------------------------------
    def start(self, now: float) -> list:
        if self._follow is not None:
            self._follow("start", now, None, None)
        return list(self._start(now)) if self._start is not None else []

    def push(self, name: str, value: Any, now: float) -> list:
        if self._follow is not None:
            self._follow("input", now, name, value)
        return self._push[name](value, now)

    def handler(self, name: str) -> Callable[[Any, float], list]:
        """The event function of input ``name``: ``handler(name)(value, now) == push(name, value, now)``."""
        run, step = self._push[name], self._follow
        if step is None:
            return run

        def followed(value: Any, now: float) -> list:
            step("input", now, name, value)
            return run(value, now)
        return followed

    def next_due(self) -> float | None:
        return self._heap[0][0] if self._heap else None

    def fire_due(self, now: float) -> list:
        if self._follow is not None:
            self._follow("timer", now, None, None)
        _, _, node = heapq.heappop(self._heap)
        return list(self._timers[node](now))

    # ---- inspection -----------------------------------------------------------
    def value(self, name: str) -> Any:
        """The current value of a signal by name (tests, dashboards)."""
        return self.V[self.names.index(name)]
