"""Real-time priority for the controller's process (``scarab run --realtime``).

A reading's reaction (reading in, command out) takes tens of microseconds; what makes a
reaction late is the time the process waits to run at all: behind other processes of a
busy machine, behind its own async worker, behind a processor of a virtual machine
waking from idle.  ``--realtime`` takes all three away, as real-time robot software
does (ROS 2's real-time guide: a ``SCHED_FIFO`` thread, memory that never pages):

* the process runs under ``SCHED_FIFO``, so it runs the moment it is ready, before any
  ordinary process (the kernel still keeps 5 % of each second for the others:
  ``/proc/sys/kernel/sched_rt_runtime_us``).  ``SCHED_RESET_ON_FORK``: the processes it
  starts (the async worker, helpers) are ordinary ones, so a long computation can never
  take a processor from the machine;
* the wall clock waits the last ``SPIN`` seconds before each deadline awake
  (``WallClock(spin=...)``), since a processor that went idle may take milliseconds to
  wake on a virtual machine.

Bench figures: bench/README.md, "Async signals".
"""
from __future__ import annotations

import os

#: the priority ``--realtime`` asks for: above the kernel's own threaded interrupts' 50 is
#: not needed for a controller, and below it leaves them in front
PRIORITY = 20
#: the last part of each wait spent awake (seconds): above a virtual processor's wake-up
SPIN = 0.002


def enter_realtime(priority: int = PRIORITY) -> str | None:
    """Run this process under ``SCHED_FIFO`` at ``priority``; a warning's text when it cannot."""
    try:
        policy = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
        os.sched_setscheduler(0, policy, os.sched_param(priority))
    except AttributeError:
        return "--realtime needs Linux's SCHED_FIFO; the run goes on at ordinary priority"
    except PermissionError:
        return (f"--realtime: not allowed to run at real-time priority {priority}; the run goes on at "
                f"ordinary priority (allow it with root, CAP_SYS_NICE, or an rtprio of {priority} in "
                f"/etc/security/limits.conf)")
    return None
