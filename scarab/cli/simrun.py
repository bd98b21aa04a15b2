"""``scarab run --sim WORLD``: the spec's robots in the built-in simulator."""
from __future__ import annotations

import sys
from dataclasses import dataclass


@dataclass
class SimHandle:
    sources: list

    def summary(self) -> str:
        from ..sim import sim_summary

        return sim_summary(self.sources)


def make_sim(world_path: str, plan: dict, seed: int | None) -> SimHandle | None:
    """Load the world and make lockstep sources for the plan's robots; None after printing an error."""
    from ..sim import WorldError, load_world, make_sim_sources

    names = [None if r == "" else r for r in plan.get("robots", [])] or [None]
    try:
        world = load_world(world_path)
        return SimHandle(make_sim_sources(world, names, seed=seed))
    except WorldError as exc:
        print(exc.render(), file=sys.stderr)
        return None
    except OSError as exc:
        print(f"error: cannot read world {world_path}: {exc.strerror}", file=sys.stderr)
        return None
