"""What ``scarab run`` and ``scarab replay`` do, outside the CLI's option parsing."""
from __future__ import annotations

import gc
import json
import sys
from dataclasses import dataclass, field
from typing import Any

from ..errors import UsageError
from ..robots.constants import ConstantsError
from ..runtime.clock import VirtualClock, WallClock
from ..runtime.codegen import PlanError, plan_intact
from ..runtime.typecheck import EventsError
from ..runtime.values import to_json


@dataclass
class RunOptions:
    """What ``scarab run`` was asked to do (``common.run_options`` makes it from the options)."""

    spec: str
    inputs: str | None = None
    sim: str | None = None
    seed: int | None = None
    duration: float | None = None
    speed: float | None = None
    record: str | None = None
    record_signals: str | None = None
    params: dict[str, str] = field(default_factory=dict)
    quiet: bool = False
    #: print every output event, also on a robot (there: only changed values by default)
    events: bool = False
    #: read and write the plan cache (``--no-cache``: compile every time)
    cache: bool = True
    robot_args: list[str] = field(default_factory=list)
    dashboard: bool = False
    dashboard_port: int = 8765
    dashboard_host: str = "127.0.0.1"
    watch: bool = False
    #: real-time priority and the waits' last 2 ms awake (runtime/realtime.py)
    realtime: bool = False


def _err(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def load_plan(spec: str, params: dict[str, str], lint: bool = True,
              cache: bool = False) -> tuple[dict, list[str]]:
    """A plan from a .plan.json or the plan cache (no compiler loaded), or by compiling a
    spec; and the files it came from.

    With ``cache``, a spec's plan comes from the plan cache (``cache.py``) when its files
    are unchanged, and a plan compiled is stored there.

    Raises:
        PlanError: the plan file cannot be read.
        UsageError: --param given with a compiled plan.
        SpecError: the spec has errors.
    """
    if spec.endswith(".json"):
        if params:
            raise UsageError("--param needs the spec, not a compiled plan: build the plan again with --param")
        return read_plan(spec), [spec]
    if cache:
        from .cache import PlanCache

        return PlanCache(warn=lambda m: _err(f"warning: {m}")).get(spec, params, lambda: _compile(spec, params, lint))
    compiled = _compile(spec, params, lint)
    return compiled.ir, compiled.files


def read_plan(path: str) -> dict:
    """A plan file (``scarab build``), read within ``limits.PLAN_BYTES`` as UTF-8 JSON.

    Raises:
        PlanError: it cannot be read, or is not a plan (a damaged one is refused when it runs).
    """
    from .. import limits
    from ..files import FileError, decode, open_regular, parse_json

    try:
        with open_regular(path, limits.PLAN_BYTES, "plan") as fh:
            plan = parse_json(decode(fh.read()), limits.JSON_DEPTH)
    except FileError as exc:
        where = f" (line {exc.line}, column {exc.col})" if exc.line is not None else ""
        raise PlanError(f"cannot read plan {path}: {exc.message}{where}") from None
    if not isinstance(plan, dict) or "scarab_plan" not in plan:
        raise PlanError(f"{path} is not a Scarab plan (make one with scarab build SPEC -o {path})")
    return plan


def _compile(spec: str, params: dict[str, str], lint: bool):
    from ..compiler import compile_file

    return compile_file(spec, params, lint=lint)


class _Printer:
    """Output events as JSON lines on stdout: all of them, or only values that changed.

    With ``changes``, an output is printed when its value differs from the last one
    printed for it (the first one always); ``quiet`` prints none.
    """

    def __init__(self, quiet: bool, changes: bool = False):
        self.quiet = quiet
        self.changes = changes
        self.last: dict[str, Any] = {}
        self.out = sys.stdout

    def __call__(self, t: float, name: str, value: Any) -> None:
        if self.quiet:
            return
        if self.changes:
            if name in self.last and self.last[name] == value:
                return
            self.last[name] = value
        self.out.write(json.dumps({"t": round(t, 9), "signal": name, "value": to_json(value)}) + "\n")


def printer_for(opts: RunOptions) -> _Printer:
    """Every output event for scripted inputs and the built-in simulator; changes only on
    a robot or the simulator's server (``--events``: every one there too).

    Raises:
        UsageError: --events with --quiet.
    """
    from .robotrun import makes_links

    if opts.events and opts.quiet:
        raise UsageError("--events and --quiet contradict each other: give one")
    # robot options with --sim but no port set the robots' constants only (robotrun.py): no robot there
    robot = bool(opts.robot_args) and (not opts.sim or makes_links(opts.robot_args, True, False))
    return _Printer(opts.quiet, changes=robot and not opts.inputs and not opts.events)


class _FaultReporter:
    """Prints each failing signal's first error with its location, then counts repeats."""

    def __init__(self) -> None:
        self.seen: dict[str, int] = {}

    def __call__(self, fault) -> None:
        n = self.seen.get(fault.node, 0)
        self.seen[fault.node] = n + 1
        if n == 0:
            _err(f"{fault.location}: runtime error in '{fault.node}' at t={fault.t:.3f}s: {fault.message}\n"
                 f"  note: '{fault.node}' keeps its last value; robots are stopped until their motors fire again")

    def summary(self) -> None:
        for node, n in self.seen.items():
            if n > 1:
                _err(f"note: '{node}' failed {n} times")


def recorded_signals(plan: dict, choice: str | None) -> list[str]:
    """The signals ``--record-signals`` names: a comma list, ``all``, ``none``; default: the well-known ones.

    Raises:
        UsageError: a name the plan has no signal for.
    """
    from ..runtime.watch import find_signal, known_signals, signal_names

    if choice is None:
        return known_signals(plan)
    choice = choice.strip()
    if choice == "none":
        return []
    if choice == "all":
        return signal_names(plan)
    out = []
    for name in filter(None, (n.strip() for n in choice.split(","))):
        found = find_signal(plan, name)
        if found is None:
            known = ", ".join(signal_names(plan)) or "none"
            raise UsageError(f"--record-signals: the plan has no signal '{name}' (its signals: {known})",
                             "name signals with commas, or give all or none")
        if found not in out:
            out.append(found)
    return out


def _recorder(opts: RunOptions, plan: dict, sim_handle, constants):
    """The recording ``--record`` asks for, and the signals it records."""
    from ..runtime.record import make_header, open_recorder

    signals = recorded_signals(plan, opts.record_signals)
    truth = sim_handle.truth() if sim_handle is not None else None
    header = make_header(plan, opts.params, world=sim_handle.log_world() if sim_handle is not None else None,
                         truth_robots=truth.robots if truth is not None else (), signals=signals,
                         constants=constants)
    recorder = open_recorder(opts.record, header, truth)
    if sim_handle is not None:
        sim_handle.sample_at_refresh(recorder.sample_truth)
    return recorder, signals


def make_dashboard(program, plan: dict, opts: RunOptions):
    """The live page of the run, listening already; its address is printed.

    Raises:
        DashboardError: a host input of the wrong type, or the address cannot be bound.
    """
    from ..dashboard import Dashboard
    from . import render

    try:
        svg = render.image(render.dot(plan, values=True, rankdir="TB"), "svg").decode("utf-8", "replace")
    except render.RenderError:
        svg = None  # the page lays the graph out itself
    dash = Dashboard(program, plan, opts.dashboard_host, opts.dashboard_port, svg)
    _err(f"dashboard: {dash.url}")
    return dash


def _fan_out(watchers: dict[str, list]):
    """One ``Watched`` report that calls each of a signal's watchers."""
    def report(t: float, name: str, value: Any) -> None:
        for watcher in watchers[name]:
            watcher(t, name, value)
    return report


def on_wall_clock(speed: float | None, sources) -> bool:
    """Whether a run goes on the wall clock: at a ``--speed``, or with a source that is real
    time (a robot, the dashboard); else on simulated time, as fast as the CPU allows."""
    return speed is not None or any(s.realtime for s in sources)


def run_spec(opts: RunOptions) -> int:
    from ..runtime.engine import Engine
    from ..runtime.program import Program
    from ..runtime.record import ScriptedSource, read_events
    from ..runtime.watch import Watched

    if opts.record_signals is not None and not opts.record:
        raise UsageError("--record-signals needs --record LOG (the signals are written into the log)")
    printer = printer_for(opts)
    plan, files = load_plan(opts.spec, opts.params, cache=opts.cache)
    faults = _FaultReporter()
    links, constants, map_file = [], None, None  # without options or --sim, the robot model's constants
    if opts.robot_args or opts.sim:
        from .robotrun import robot_setup

        links, constants, map_file = robot_setup(opts.robot_args, plan, sim=bool(opts.sim),
                                                 scripted=bool(opts.inputs))
    try:
        program = Program(plan, constants=constants)
    except PlanError as exc:
        if not opts.spec.endswith(".json"):
            raise  # a plan the compiler just made: a bug, reported as the plan's error
        raise PlanError(f"{opts.spec}: {exc}") from None  # which file
    sources = []
    sim_handle = None
    # an async signal's results are inputs of the program, but its executor gives them
    given = {n: t for n, t in program.inputs.items() if n not in program.asyncs}
    if opts.inputs:
        sources.append(ScriptedSource(read_events(opts.inputs, given), opts.inputs, given))
    if opts.sim:
        from .simrun import make_sim

        sim_handle = make_sim(opts.sim, plan, opts.seed)
        sources.extend(sim_handle.sources)
    sources.extend(links)
    if opts.dashboard:
        # first among the sources, so closed last: the robots get their stop before the page its goodbye
        dashboard = make_dashboard(program, plan, opts)
        sources.insert(0, dashboard)
    if not sources and given and opts.duration is None:
        raise UsageError("this spec reads inputs (" + ", ".join(sorted(given)) + ") but none are connected",
                         "give --inputs EVENTS.jsonl, --sim WORLD, or a robot (--serial PORT / --tcpip HOST:PORT)")
    wall = on_wall_clock(opts.speed, sources)
    if opts.realtime and not wall:
        raise UsageError("--realtime is for runs on the wall clock, and this one runs on simulated time",
                         "run on a robot, or give --speed 1 (with --sim or --inputs)")
    spin = 0.0
    if opts.realtime:
        from ..runtime.realtime import SPIN, enter_realtime

        spin, refused = SPIN, enter_realtime()
        if refused:
            _err(f"warning: {refused}")
    clock = WallClock(opts.speed or 1.0, spin=spin) if wall else VirtualClock()
    if program.asyncs:  # async signals: computed off the tick, their results come in as events
        from ..runtime.executor import executor_for

        sources.append(executor_for(program, clock))
    # every constant of the run (a reloaded plan may read others), else the model's it reads
    recorder, signals = _recorder(opts, plan, sim_handle, constants or program.constants) if opts.record else (None, [])
    sinks = [printer] + ([recorder.output] if recorder else [])
    watchers: dict[str, list] = {name: [recorder.signal] for name in signals}
    if map_file is not None:  # --map: the obstacles are saved as they change
        from ..runtime.mapfile import MapSaver
        from ..runtime.watch import find_signal

        saver = MapSaver(map_file, find_signal(plan, "obstacles"))
        sources.insert(0, saver)  # closed last: the robots get their stop before the map its last write
        watchers.setdefault(saver.signal, []).append(saver.changed)
    runs = Watched(program, list(watchers), _fan_out(watchers)) if watchers else program
    engine = Engine(runs, sources, clock, sinks, recorder, on_warning=lambda s, m: _err(f"warning: {s}: {m}"))
    program.on_fault = lambda f: (faults(f), engine.fault(f))
    if opts.dashboard:
        engine.on_swap.append(lambda report: dashboard.swapped(report, engine.program))
    reloader = None
    if opts.watch:
        from .reload import Reloader

        # a save is compiled as `scarab check` does (no lint), and cached unless --no-cache
        again = lambda spec, params: load_plan(spec, params, lint=False, cache=opts.cache)  # noqa: E731
        reloader = Reloader(engine, opts.spec, opts.params, files, again).start()
    code = 0
    # launch.py's fast path starts with the collector off: start-up makes no garbage worth
    # collecting.  What start-up made lives as long as the run (the plan, the program, its
    # params: a navigation mesh...): frozen, the collector's passes never go through it,
    # which would hold up a reaction for milliseconds (bench/README.md, "Async signals")
    gc.freeze()
    gc.enable()
    try:
        summary = engine.run(opts.duration)
    except KeyboardInterrupt:
        _err("interrupted: motors stopped")
        code = 130
    except SystemExit as exc:
        _err("terminated: motors stopped")
        code = exc.code if isinstance(exc.code, int) else 1
    except OSError as exc:  # a robot link that cannot be opened, a port that vanished
        _err(f"error: {exc}")
        code = 1
    else:
        sys.stdout.flush()
        if sim_handle is not None:
            _err(sim_handle.summary())
        swaps = f", {summary.swaps} reload{'s' if summary.swaps != 1 else ''}" if summary.swaps else ""
        _err(f"run ended ({summary.reason}) at t={summary.t_end:.3f}s: {summary.events} input events, "
             f"{summary.outputs} outputs, {len(summary.faults)} runtime errors{swaps}")
    finally:
        if reloader is not None:
            reloader.stop()
        sys.stdout.flush()
        if recorder is not None:
            recorder.close(engine.summary.t_end, engine.summary.reason)
        faults.summary()
    return code


def replay(log, sinks=(), watch=(), report=None, on_fault=None):
    """Run a log's inputs through its plan again, on a virtual clock; the run's summary.

    Args:
        log: a ``Log`` (``scarab.runtime.record.load_log``).
        sinks: called as ``sink(t, output, value)``.
        watch: signal names to report to ``report(t, name, value)`` (see ``Watched``).
        on_fault: called with each runtime error.
    """
    from ..runtime.engine import Engine
    from ..runtime.program import Program
    from ..runtime.record import ReplaySource
    from ..runtime.watch import Watched

    if not plan_intact(log.plan):
        raise EventsError(f"{log.path}:1: the log's plan was changed after it was recorded (its digest does "
                          "not match): the log is damaged")
    try:
        program = Program(log.plan, constants=log.header.get("constants"))  # the constants of the run
    except PlanError as exc:
        raise EventsError(f"{log.path}:1: the log's plan cannot run: {exc}") from None
    except ConstantsError as exc:
        raise EventsError(f"{log.path}:1: the log's robot constants cannot be used: {exc}") from None
    program.on_fault = on_fault
    runs = Watched(program, watch, report) if watch else program
    engine = Engine(runs, [ReplaySource(log.events, log.path, program.inputs)], VirtualClock(), sinks)
    return engine.run(log_end(log))


def log_end(log) -> float:
    """Where a log's run ended: its end record, else (a log cut short, or older than end
    records) its last record's time, so that a replay of timers ends."""
    if log.end is not None:
        return log.end
    return max((r[0] for part in (log.events, log.outputs, log.signals, log.truth) for r in part), default=0.0)


def replay_log(path: str, check: bool, quiet: bool) -> int:
    from ..runtime.record import load_log

    log = load_log(path)
    if log.cut_short:
        if check:
            raise EventsError(f"{path}: the log does not say where the run ended: it is cut short, so it "
                              "cannot be checked", "record the run again: a whole log ends with the end of its run")
        _err(f"warning: {path} is cut short (it does not say where the run ended): replaying up to its "
             f"last record, at t={log_end(log):.3f}s")
    elif log.end is None:
        _err(f"note: {path} is from before logs said where the run ended: replaying up to its last record, "
             f"at t={log_end(log):.3f}s")
    got: list = []

    def keep(t, name, value):
        got.append((t, name, to_json(value)))

    summary = replay(log, [_Printer(quiet), keep], on_fault=_FaultReporter())
    if check:
        want = [tuple(x) for x in log.outputs]
        if got != want:
            for i, (a, b) in enumerate(zip(got, want)):
                if a != b:
                    _err(f"replay differs at output {i + 1}: recorded {b}, replayed {a}")
                    return 1
            _err(f"replay differs: recorded {len(want)} outputs, replayed {len(got)}")
            return 1
        _err(f"replay matches the recording: {len(got)} outputs")
    else:
        _err(f"replayed {summary.events} input events, {summary.outputs} outputs")
    return 0
