"""Sweeps on a real local Ray: the same rows as the local backend, a dead actor is a row, ``--ray`` from the CLI.

One Ray for the module (starting one takes seconds): ``ray.init(num_cpus=2)``; the
backend uses a Ray that is already up and leaves it up.
"""
from __future__ import annotations

import logging
import os
import signal
import sys

from collections import deque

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


def _die(results: dict, sent_calls: list, pending: list, suspects: set):
    """``RayBackend._died`` on a fake of Ray's calls: ``results`` per call, a value or an exception."""
    from collections import deque
    from types import SimpleNamespace

    from scarab.sweep.cluster import RayBackend

    def get(ref, timeout=None):
        if isinstance(results[ref], Exception):
            raise results[ref]
        return results[ref]
    killed, rows = [], []
    fake_ray = SimpleNamespace(get=get, kill=killed.append, exceptions=ray.exceptions)
    actor_class = SimpleNamespace(remote=lambda *a: "new actor")
    inflight = {ref: (0, task) for ref, task in sent_calls}
    sent, actors, pending = {0: deque(ref for ref, _ in sent_calls)}, {0: "old actor"}, deque(pending)
    RayBackend()._died(fake_ray, 0, actors, actor_class, "job", sent, inflight, pending,
                       lambda i, row: rows.append((i, row)), suspects)
    assert (killed, actors, inflight, list(sent[0])) == (["old actor"], {0: "new actor"}, {}, [])
    return rows, list(pending)


class Dead(ray.exceptions.RayActorError):
    def __init__(self):
        Exception.__init__(self, "the actor died")


def test_a_dead_actor_s_finished_call_keeps_its_row_and_its_unfinished_ones_go_back_as_suspects():
    # ray.wait gives one ready call at a time: the actor may have finished a call (not read
    # yet) and died with two more unfinished; Ray may have started either of them first
    suspects = set()
    rows, pending = _die({"a": (0, "row of run 0"), "b": Dead(), "c": Dead()},
                         [("a", (0, 0, 1)), ("b", (1, 0, 2)), ("c", (2, 0, 3))], [(3, 0, 4)], suspects)
    assert rows == [(0, "row of run 0")]
    assert pending == [(1, 0, 2), (2, 0, 3), (3, 0, 4)] and suspects == {1, 2}


def test_an_actor_that_dies_with_one_unfinished_call_died_in_that_run():
    suspects = {1, 2}
    rows, pending = _die({"b": Dead()}, [("b", (1, 0, 2))], [(2, 0, 3)], suspects)
    assert [(i, r.status, r.detail) for i, r in rows] == [
        (1, "error", "the worker process died during this run (Ray: the actor died)")]
    assert pending == [(2, 0, 3)] and suspects == {2}


def test_a_suspect_runs_alone_on_its_actor():
    from types import SimpleNamespace

    from scarab.sweep.cluster import RayBackend

    sends, inflight = [], set()

    def remote(*task):  # a call: what else was in flight when it was made
        sends.append((task[0], sorted(inflight)))
        inflight.add(task[0])
        return task[0]

    def wait(refs, num_returns, timeout):
        return [min(refs)], []

    def get(ref, timeout=None):
        inflight.discard(ref)
        return ref, "row"
    fake_ray = SimpleNamespace(wait=wait, get=get, exceptions=ray.exceptions)
    rows = []
    RayBackend()._loop(fake_ray, {0: SimpleNamespace(run=SimpleNamespace(remote=remote))}, None, "job",
                       deque([(0, 0, 1), (1, 0, 2), (2, 0, 3), (3, 0, 4)]), lambda i, r: rows.append(i), {0, 2})
    # runs 0 and 2 are suspects (their actor died with another run unfinished): each went alone
    assert sends == [(0, []), (1, []), (2, []), (3, [])] and rows == [0, 1, 2, 3]


def test_without_suspects_an_actor_has_two_calls_in_flight():
    from types import SimpleNamespace

    from scarab.sweep.cluster import RayBackend

    sends, inflight = [], set()

    def remote(*task):
        sends.append((task[0], sorted(inflight)))
        inflight.add(task[0])
        return task[0]

    def get(ref, timeout=None):
        inflight.discard(ref)
        return ref, "row"
    fake_ray = SimpleNamespace(wait=lambda refs, num_returns, timeout: ([min(refs)], []), get=get,
                               exceptions=ray.exceptions)
    RayBackend()._loop(fake_ray, {0: SimpleNamespace(run=SimpleNamespace(remote=remote))}, None, "job",
                       deque([(0, 0, 1), (1, 0, 2), (2, 0, 3)]), lambda i, r: None)
    assert sends == [(0, []), (1, [0]), (2, [1])]
