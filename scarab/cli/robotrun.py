"""The robot options of ``scarab run``: Khepera links (``--serial``, ``--tcpip``) and the robots' constants."""
from __future__ import annotations

from typing import Any


def makes_links(args: list[str], sim: bool, scripted: bool) -> bool:
    """True when the robot options make Khepera links: they name a port, or the run has no --sim nor --inputs.

    Raises:
        OptionError: an option that does not exist, or misses its value.
    """
    from ..khepera.options import gives_port

    return bool(args) and (not (sim or scripted) or gives_port(args))


def robot_setup(args: list[str], plan: dict, sim: bool,
                scripted: bool) -> tuple[list, dict[str, dict[str, Any]], str | None]:
    """The Khepera sources the options ask for, every robot's constants (by robot, ``""``: the default one),
    and the map file the run writes (``--map``; None for none).

    The options make links when they name a port, or when the run has neither ``--sim``
    nor ``--inputs``; otherwise they set the robots' figures only: from the robot's
    profile (``--profile``; in a ``--sim`` run, by default the simulator's own, ``sim``)
    or the robot model's, with the figure options (``--axle``, ``--ir-3-lin-a``...) over it.

    A robot's map file (``--map``, ``--mapro``) is read here, before anything moves: its
    points are the robot's constant ``saved_map``.

    Raises:
        OptionError: an option is unknown or its value is wrong (the hint names the docs).
        MapFileError: a map file that cannot be read, or has a bad entry (located).
        UsageError: ``--map`` for a spec without an ``obstacles`` signal, or two maps to write.
    """
    from ..khepera.config import robot_constants
    from ..khepera.options import OptionError, robot_configs_from_args

    names = [None if r == "" else r for r in plan.get("robots", [])] or [None]
    profiles = plan.get("robot_profiles", {})
    robots = {n: profiles.get("" if n is None else n) for n in names}
    try:
        links = makes_links(args, sim, scripted)
        configs = robot_configs_from_args(args, robots, links=links, default_profile="sim" if sim else None)
    except OptionError as exc:
        if exc.hint is None:
            exc.hint = "scarab run --help lists the robot options (scarab run SPEC --serial PORT, --tcpip HOST:PORT, ...)"
        raise
    constants = {("" if n is None else n): robot_constants(cfg) for n, cfg in configs.items()}
    _read_maps(configs, constants)
    to_write = _map_to_write(configs, plan)
    if not links:
        return [], constants, to_write
    from ..khepera.link import KheperaSource

    return [KheperaSource(cfg, robot=name) for name, cfg in configs.items()], constants, to_write


def _read_maps(configs: dict, constants: dict[str, dict[str, Any]]) -> None:
    """Each robot's ``saved_map``: the points of its map file, each file read once."""
    from ..runtime.mapfile import read_map

    read: dict[str, list] = {}
    for name, cfg in configs.items():
        if cfg.map_file is None:
            continue
        if cfg.map_file not in read:
            # as JSON writes tuples, as a recording's header keeps them
            read[cfg.map_file] = [[x, y] for x, y in read_map(cfg.map_file, must_exist=cfg.map_readonly)]
        constants["" if name is None else name]["saved_map"] = read[cfg.map_file]


def _map_to_write(configs: dict, plan: dict) -> str | None:
    """The one map file ``--map`` asks the run to write, checked to be writable."""
    from ..errors import UsageError
    from ..runtime.mapfile import check_writable
    from ..runtime.watch import find_signal

    paths = sorted({cfg.map_file for cfg in configs.values() if cfg.map_file and not cfg.map_readonly})
    if not paths:
        return None
    if len(paths) > 1:
        raise UsageError(f"--map: a run writes one map file, not {len(paths)} ({', '.join(paths)})",
                         "give the robots one --map FILE, or --mapro for the maps they only read")
    if find_signal(plan, "obstacles") is None:
        raise UsageError(f"--map {paths[0]}: the spec has no 'obstacles' signal to save",
                         "use the map library (use: [map]), or read a map without saving it with --mapro")
    check_writable(paths[0])
    return paths[0]
