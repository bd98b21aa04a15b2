"""The Ray backend: a local Ray (``--ray auto``) or a cluster's (``--ray ADDRESS``), an actor per CPU.

The job (the plans and the worlds) goes into Ray's object store once; each actor reads
it once when it starts, so a world is loaded once per worker, as in the local backend.
A run is then a call on an actor with its index, template and seed: small arguments
and a small row back.  Each actor has two calls in flight, so it never waits for the
next run.  When an actor dies, a new one takes its place; the run it died in becomes an
error row, found for certain (``RayBackend._died``), and its other runs go on.

Ray is optional (``pip install 'scarab[ray]'``).  On a cluster every node needs Scarab
installed, the same version: the actors check it when they start.
"""
from __future__ import annotations

import logging
import os
from collections import deque
from typing import Any

from .. import __version__
from ..errors import UsageError
from .pool import Done, Task
from .work import ERROR, Row, Runner, run_row, run_task

#: calls in flight per actor: one running, one waiting, so an actor never idles between runs
DEPTH = 2


class SweepActor:
    """A Ray actor: the job, kept for every run it makes."""

    def __init__(self, job, runner: Runner) -> None:
        self.job, self.runner = job, runner

    def version(self) -> str:
        return __version__

    def run(self, index: int, template: int, seed: Any) -> tuple[int, Row]:
        return index, run_task(self.job, template, seed, self.runner)


def import_ray():
    """The ``ray`` module, or a usage error that says how to install it."""
    try:
        import ray
    except ImportError:
        raise UsageError("--ray needs Ray, which is not installed", "pip install 'scarab[ray]'") from None
    return ray


class RayBackend:
    """Runs on Ray: ``address`` is ``auto`` (start a Ray on this machine) or a cluster's address.

    Args:
        jobs: how many actors (default: the cluster's CPUs).
        runner: what an actor calls per run.
    """

    def __init__(self, address: str = "auto", jobs: int | None = None, runner: Runner = run_row) -> None:
        self.address, self.jobs, self.runner = address, jobs, runner
        self.description = f"Ray ({'a local Ray' if address == 'auto' else address})"

    def _init(self, ray) -> None:
        quiet = {"logging_level": logging.WARNING, "log_to_driver": False}
        try:
            if self.address == "auto":
                ray.init(num_cpus=self.jobs or os.cpu_count(), include_dashboard=False, **quiet)
            else:
                ray.init(address=self.address, **quiet)
        except (ConnectionError, ValueError, RuntimeError) as exc:
            raise UsageError(f"--ray {self.address}: cannot start or reach Ray: {exc}") from None

    def run(self, job, tasks: list[Task], done: Done) -> None:
        """Run ``tasks`` on actors; ``done(index, row)`` for each as it finishes (see the module)."""
        ray = import_ray()
        started = not ray.is_initialized()  # a Ray already up (a test's, a notebook's) is used and left up
        if started:
            self._init(ray)
        actors: dict[int, Any] = {}
        try:
            n = self.jobs or max(1, int(ray.cluster_resources().get("CPU", 1)))
            self.description += f", {n} actor{'s' if n != 1 else ''}"
            actor_class = ray.remote(num_cpus=1, max_restarts=0)(SweepActor)
            job_ref = ray.put(job)
            actors = {slot: actor_class.remote(job_ref, self.runner) for slot in range(min(n, len(tasks)))}
            try:
                versions = ray.get([a.version.remote() for a in actors.values()])
            except ray.exceptions.RayError as exc:
                raise UsageError(f"Ray's workers cannot run Scarab: {exc}",
                                 "install Scarab on every node of the cluster") from None
            if any(v != __version__ for v in versions):
                raise UsageError(f"Ray's workers run Scarab {', '.join(sorted(set(versions)))}, this is {__version__}",
                                 "install the same Scarab on every node of the cluster")
            self._loop(ray, actors, actor_class, job_ref, deque(tasks), done)
            for a in actors.values():  # done: each ends when its calls are (ray.kill would be a crash to Ray)
                a.__ray_terminate__.remote()
            actors = {}
        finally:
            for a in actors.values():  # stopped halfway (Ctrl-C, an error): at once
                ray.kill(a)
            if started:
                ray.shutdown()

    def _loop(self, ray, actors: dict, actor_class, job_ref, pending: deque, done: Done,
              suspects: set[int] | None = None) -> None:
        sent: dict[int, deque] = {slot: deque() for slot in actors}  # per actor, its calls oldest first
        inflight: dict[Any, tuple[int, Task]] = {}
        suspects = set() if suspects is None else suspects  # runs of an actor that died with others: each alone

        def fill(slot: int) -> None:
            while len(sent[slot]) < DEPTH and pending:
                if sent[slot] and (pending[0][0] in suspects or inflight[sent[slot][0]][1][0] in suspects):
                    return
                task = pending.popleft()
                ref = actors[slot].run.remote(*task)
                inflight[ref] = (slot, task)
                sent[slot].append(ref)

        for slot in actors:
            fill(slot)
        while inflight:
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.5)  # a timeout: Ctrl-C gets through
            for ref in ready:
                if ref not in inflight:  # a call of an actor that died, already put back
                    continue
                slot, task = inflight[ref]
                try:
                    index, row = ray.get(ref)
                except ray.exceptions.RayActorError:
                    self._died(ray, slot, actors, actor_class, job_ref, sent, inflight, pending, done, suspects)
                    fill(slot)
                    continue
                except ray.exceptions.RayError as exc:  # the call failed, the actor lives on
                    index, row = task[0], Row(ERROR, f"Ray could not make this run: {type(exc).__name__}: {exc}")
                del inflight[ref]
                sent[slot].remove(ref)
                done(index, row)
                fill(slot)

    def _died(self, ray, slot: int, actors: dict, actor_class, job_ref, sent: dict, inflight: dict,
              pending: deque, done: Done, suspects: set[int]) -> None:
        """The actor in ``slot`` died: a new one in its place, and its runs without a result go on.

        A call that finished before the death keeps its row (``ray.wait`` gives one ready
        call at a time, so it may not have been read yet).  When one call had no result,
        the actor died in it: that run is an error row.  When several had none, which one
        it died in is not known (Ray does not always start an actor's calls in the order
        they were made): they go back as *suspects*, each to run alone on an actor, and
        since a run is deterministic, the one that kills an actor does so again, alone.
        """
        calls, unfinished = sent[slot], []
        while calls:
            ref = calls.popleft()
            _, task = inflight.pop(ref)
            try:
                index, row = ray.get(ref, timeout=10)
            except ray.exceptions.RayActorError:
                unfinished.append(task)
                continue
            except (ray.exceptions.RayError, ray.exceptions.GetTimeoutError) as exc:
                index, row = task[0], Row(ERROR, f"Ray could not make this run: {type(exc).__name__}: {exc}")
            done(index, row)
        ray.kill(actors[slot])
        actors[slot] = actor_class.remote(job_ref, self.runner)
        if len(unfinished) == 1:
            suspects.discard(unfinished[0][0])
            done(unfinished[0][0], Row(ERROR, "the worker process died during this run (Ray: the actor died)"))
        else:
            suspects.update(task[0] for task in unfinished)
            pending.extendleft(reversed(unfinished))


__all__ = ["DEPTH", "RayBackend", "SweepActor", "import_ray"]
