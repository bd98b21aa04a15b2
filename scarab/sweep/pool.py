"""The local backend: worker processes on this machine, each with the job once and one run at a time.

A worker gets the :class:`~scarab.sweep.prepare.Job` (the plans and the worlds) when it
starts, then runs (an index, a template, a seed) over its own pipe, and answers each
with its row.  It has two runs at a time: one it makes, one waiting, so it never waits
for this process between runs.  It makes them in order, so when a worker dies (a crash,
the out-of-memory killer) the run it was making is its oldest: that run becomes an
error row, the other goes back, a new worker takes its place, and the sweep goes on.

Workers are forked from a fork server that has imported the run path, not from this
process: they start warm, and inherit neither this process's threads (the progress
bar's) nor the pipes of the other workers.

Each worker starts a session of its own (``os.setsid``).  Linux shares the cores
between sessions first (``sched_autogroup_enabled``): in the sweep's session, all the
workers together would get what one command gets while other sessions are busy, and
two workers would run no faster than one.  In their own sessions each gets what a
command of its own would.  Out of the terminal's session, no Ctrl-C reaches them: the
sweep stops them itself (``terminate``) and keeps what finished.  When the sweep is
killed (``kill -9``), each worker's watch thread reads the end of a lifeline pipe that
only the sweep writes to, and ends the worker at once, in the middle of a run too.
(The kernel's parent-death signal would not do: a worker's parent is the fork server,
which lives on as long as any worker does.)
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from collections import deque
from dataclasses import dataclass, field
from multiprocessing.connection import wait
from typing import Any, Callable

from .work import ERROR, Row, Runner, run_row, run_task

#: ``(index, template, seed)``: a run as a worker gets it
Task = tuple[int, int, Any]
#: ``done(index, row)``: called in the sweep's thread as each run finishes
Done = Callable[[int, Row], None]


def died(exitcode: int | None) -> Row:
    """The row of a run whose worker process died under it."""
    if exitcode is not None and exitcode < 0:
        try:
            how = f"killed by signal {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"killed by signal {-exitcode}"
    else:
        how = f"exit code {exitcode}"
    return Row(ERROR, f"the worker process died ({how}) during this run")


#: a worker's exit code when its sweep is gone (nobody reads it: the sweep is dead)
ORPHANED = 3


def _watch(lifeline) -> None:
    """End this worker when the sweep is gone: its lifeline reads EOF only when the sweep's end closes."""
    try:
        lifeline.recv_bytes()
    except (EOFError, OSError):
        pass
    os._exit(ORPHANED)  # at once, in the middle of a run: nothing of the worker's is worth keeping


def _serve(conn, lifeline, job, runner: Runner, own_session: bool = True) -> None:
    """A worker's loop: a task in, its row out, until told to stop or the sweep is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the sweep's to handle
    if own_session and hasattr(os, "setsid"):
        os.setsid()  # a CPU share of its own (see the module); a fork server's child never leads a group
    threading.Thread(target=_watch, args=(lifeline,), daemon=True, name="lifeline").start()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        index, template, seed = task
        row = run_task(job, template, seed, runner)
        try:
            conn.send((index, row))
        except OSError:
            return


#: runs sent to a worker ahead: one running, one waiting in its pipe, so that it never waits for this
#: process (busy writing a row, or not given the CPU on a loaded machine) between two runs
DEPTH = 2


@dataclass
class _Worker:
    process: Any
    conn: Any
    #: the runs sent and not answered, oldest first: a worker runs them in order
    tasks: deque = field(default_factory=deque)
    stopped: bool = False


class LocalBackend:
    """Runs on ``jobs`` worker processes of this machine (``runner``: what a worker calls per run).

    ``own_session=False`` keeps the workers in this process's session (and its CPU share: see the module).
    """

    def __init__(self, jobs: int, runner: Runner = run_row, own_session: bool = True) -> None:
        self.jobs, self.runner, self.own_session = max(1, jobs), runner, own_session
        self.description = f"{self.jobs} worker process{'es' if self.jobs != 1 else ''}"
        self._ctx = multiprocessing.get_context("forkserver")
        self._ctx.set_forkserver_preload(["scarab.sweep.work"])

    def _start(self, job) -> _Worker:
        mine, theirs = self._ctx.Pipe()
        process = self._ctx.Process(target=_serve, args=(theirs, self._lifeline[0], job, self.runner, self.own_session),
                                    daemon=True, name="scarab-sweep-worker")
        process.start()
        theirs.close()  # the worker holds the other end alone: when it dies, this end reads EOF
        return _Worker(process, mine)

    def run(self, job, tasks: list[Task], done: Done) -> None:
        """Run ``tasks``; ``done(index, row)`` for each as it finishes, a dead worker's run included.

        Whatever stops it (Ctrl-C, an error in ``done``), the workers are stopped before it returns.
        """
        pending = deque(tasks)
        # the workers' lifeline: its reading end goes to each, this process alone holds the writing end
        self._lifeline = self._ctx.Pipe(duplex=False)
        workers: list[_Worker] = []
        try:
            workers += [self._start(job) for _ in range(min(self.jobs, len(pending)))]
            for w in workers:
                self._fill(w, pending, job)
            while any(w.tasks for w in workers):
                busy = [w for w in workers if w.tasks]
                ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
                for w in busy:
                    if w.conn in ready or (w.process.sentinel in ready and w.conn.poll()):
                        try:
                            index, row = w.conn.recv()
                        except (EOFError, OSError):
                            self._died(w, job, pending, done)
                            continue
                        w.tasks.popleft()
                        self._fill(w, pending, job)  # first: the worker goes on while the row is written
                        done(index, row)
                    elif w.process.sentinel in ready:
                        self._died(w, job, pending, done)
        except BaseException:
            _stop(workers, force=True)
            raise
        else:
            _stop(workers, force=False)
        finally:
            for end in self._lifeline:
                end.close()

    def _fill(self, w: _Worker, pending: deque, job) -> None:
        """Send ``w`` runs until it has DEPTH, or the word to stop when it has none and none are left."""
        renewed = 0
        while len(w.tasks) < DEPTH and pending:
            task = pending.popleft()
            try:
                w.conn.send(task)
                w.tasks.append(task)
                continue
            except OSError:  # it died between two runs: the run goes back
                pending.appendleft(task)
            if w.tasks:  # it has runs: its end is seen through its pipe, and _died replaces it
                return
            if renewed == 3:
                raise RuntimeError("worker processes die as they start: see the messages above")
            renewed += 1
            self._renew(w, job)  # nothing of it is waited for: replace it here
        if not w.tasks and not pending and not w.stopped:
            w.stopped = True
            try:
                w.conn.send(None)
            except OSError:
                pass

    def _renew(self, w: _Worker, job) -> None:
        """A new worker process in ``w``'s place (the old one has ended)."""
        w.process.join()
        w.conn.close()
        fresh = self._start(job)
        w.process, w.conn, w.stopped = fresh.process, fresh.conn, False

    def _died(self, w: _Worker, job, pending: deque, done: Done) -> None:
        """``w`` died: the run it was making (its oldest) is an error row, the others go back."""
        w.process.join()
        running = w.tasks.popleft()
        pending.extendleft(reversed(w.tasks))
        w.tasks.clear()
        done(running[0], died(w.process.exitcode))
        if pending:
            self._renew(w, job)
            self._fill(w, pending, job)


def _stop(workers: list[_Worker], force: bool) -> None:
    """Wait for the workers to end (told to stop already), or end them (``force``)."""
    for w in workers:
        if force and w.process.is_alive():
            w.process.terminate()
    for w in workers:
        w.process.join(timeout=5)
        if w.process.is_alive():
            w.process.kill()
            w.process.join()
        w.conn.close()


__all__ = ["DEPTH", "Done", "LocalBackend", "ORPHANED", "Task", "died"]
