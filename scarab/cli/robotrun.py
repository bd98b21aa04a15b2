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


def robot_setup(args: list[str], plan: dict, sim: bool, scripted: bool) -> tuple[list, dict[str, dict[str, Any]]]:
    """The Khepera sources the options ask for, and every robot's constants (by robot, ``""``: the default one).

    The options make links when they name a port, or when the run has neither ``--sim``
    nor ``--inputs``; otherwise they set the robots' figures only: from the robot's
    profile (``--profile``; in a ``--sim`` run, by default the simulator's own, ``sim``)
    or the robot model's, with the figure options (``--axle``, ``--ir-3-lin-a``...) over it.

    Raises:
        OptionError: an option is unknown or its value is wrong (the hint names the docs).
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
    if not links:
        return [], constants
    from ..khepera.link import KheperaSource

    return [KheperaSource(cfg, robot=name) for name, cfg in configs.items()], constants
