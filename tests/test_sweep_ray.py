"""Sweeps on a real local Ray: the same rows as the local backend, a dead actor is a row, ``--ray`` from the CLI.

One Ray for the module (starting one takes seconds): ``ray.init(num_cpus=2)``; the
backend uses a Ray that is already up and leaves it up.
"""
from __future__ import annotations

import logging
import os
import signal
import sys

import pytest
import ray
import ray.cloudpickle
from typer.testing import CliRunner

from scarab.cli.main import app
from scarab.sweep import LocalBackend, RayBackend, load_sweep, prepare, read_table, run_row, run_sweep

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SWEEP = f"""\
name: near
spec: {ROOT}/specs/wanderer.yaml
params:
  near: [300, 1000]
worlds: [{ROOT}/worlds/arena.yaml, {ROOT}/worlds/rooms.yaml]
seeds: 3
duration: 25
expect:
  - contacts: {{max: 0}}
"""


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False)
    # the crashing runner below is this module's: Ray's workers get it by value, not by import
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield
    ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    ray.shutdown()


@pytest.fixture
def plan(tmp_path):
    path = tmp_path / "near.yaml"
    path.write_text(SWEEP)
    return prepare(load_sweep(str(path)))


def crash_on_seed_2(case, figures):
    """A runner whose process dies (a segmentation fault) on the runs of seed 2."""
    if case.seed == 2:
        os.kill(os.getpid(), signal.SIGSEGV)
    return run_row(case, figures)


def rows(path) -> list[str]:
    return open(path, encoding="utf-8").read().splitlines()[1:]


def test_the_same_sweep_on_ray_gives_the_local_backend_s_rows(local_ray, plan, tmp_path):
    local, on_ray = str(tmp_path / "local.csv"), str(tmp_path / "ray.csv")
    run_sweep(plan, local, LocalBackend(2))
    backend = RayBackend("auto")
    outcome = run_sweep(plan, on_ray, backend)
    assert outcome.ran == 12 and backend.description == "Ray (a local Ray), 2 actors"
    assert sorted(rows(on_ray)) == sorted(rows(local))
    assert {r["status"] for r in read_table(on_ray).rows} == {"pass", "fail"}
    assert ray.is_initialized()  # a Ray that was up is left up


def test_an_actor_that_dies_is_a_row_and_its_other_runs_go_on(local_ray, plan, tmp_path):
    out = str(tmp_path / "crash.csv")
    outcome = run_sweep(plan, out, RayBackend("auto", runner=crash_on_seed_2))
    assert outcome.ran == 12 and len(set(rows(out))) == 12
    table = read_table(out)
    crashed = [r for r in table.rows if r["status"] == "error"]
    assert sorted(r["key"] for r in crashed) == sorted(r.key for r in plan.runs if r.seed == 2)
    assert {r["detail"] for r in crashed} == {"the worker process died during this run (Ray: the actor died)"}
    assert all(r["status"] in ("pass", "fail") for r in table.rows if r["seed"] != 2)


def test_scarab_sweep_ray_auto_uses_the_ray_that_is_up(local_ray, tmp_path):
    path = tmp_path / "near.yaml"
    path.write_text(SWEEP.replace("seeds: 3", "seeds: 1"))
    out = tmp_path / "near.csv"
    result = CliRunner().invoke(app, ["sweep", str(path), "-o", str(out), "--ray", "auto"])
    assert result.exit_code == 1, result.output  # near 1000 touches a wall
    first = result.output.splitlines()[0]
    assert first == (f"sweep near: 4 runs (2 param combinations x 2 worlds x 1 seed), 25 s each, on Ray (a local Ray); "
                     f"results: {out}")
    assert len(rows(out)) == 4


def test_a_dead_actor_s_finished_call_keeps_its_row_and_only_the_run_it_died_in_is_an_error():
    # ray.wait gives one ready call at a time: the actor may have finished its oldest call
    # (not read yet) and died in the next; the third never started
    from collections import deque
    from types import SimpleNamespace

    from scarab.sweep.cluster import RayBackend

    class Dead(ray.exceptions.RayActorError):
        def __init__(self):
            Exception.__init__(self, "the actor died")

    results = {"a": (0, "row of run 0"), "b": Dead(), "c": Dead()}

    def get(ref, timeout=None):
        if isinstance(results[ref], Exception):
            raise results[ref]
        return results[ref]
    killed, made = [], []
    fake_ray = SimpleNamespace(get=get, kill=killed.append, exceptions=ray.exceptions)
    actor_class = SimpleNamespace(remote=lambda *a: made.append(a) or "new actor")
    sent = {0: deque(["a", "b", "c"])}
    inflight = {"a": (0, (0, 0, 1)), "b": (0, (1, 0, 2)), "c": (0, (2, 0, 3))}
    pending, rows = deque([(3, 0, 4)]), []
    actors = {0: "old actor"}
    RayBackend()._died(fake_ray, 0, actors, actor_class, "job", sent, inflight, pending,
                       lambda i, row: rows.append((i, row)))
    assert rows[0] == (0, "row of run 0")
    assert rows[1][0] == 1 and rows[1][1].status == "error" and len(rows) == 2
    assert list(pending) == [(2, 0, 3), (3, 0, 4)]  # the call that never started goes first
    assert (killed, actors, inflight, list(sent[0])) == (["old actor"], {0: "new actor"}, {}, [])
