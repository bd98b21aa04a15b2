"""``scarab run --realtime``: real-time priority for the controller, not for what it starts; waits that end awake."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from scarab.runtime import clock as clock_mod
from scarab.runtime.clock import WallClock
from scarab.runtime.realtime import PRIORITY

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class FakeTime:
    """A monotonic clock that moves 0.25 ms each time it is read, and records the naps asked for."""

    def __init__(self) -> None:
        self.t, self.naps = 0.0, []

    def monotonic(self) -> float:
        self.t += 0.00025
        return self.t

    def sleep(self, s: float) -> None:
        self.naps.append(s)
        self.t += s


def test_a_spinning_wall_clock_sleeps_until_the_spin_then_waits_awake(monkeypatch):
    fake = FakeTime()
    monkeypatch.setattr(clock_mod._time, "sleep", fake.sleep)
    clock = WallClock(1.0, monotonic=fake.monotonic, spin=0.002)
    clock.wait_until(0.1)
    assert clock.now() >= 0.1
    naps = [n for n in fake.naps if n > 0]
    # asleep until 2 ms before the deadline at the latest, then only sleep(0): awake
    assert naps and all(n <= 0.05 for n in naps)
    asleep_until = sum(naps)
    assert 0.1 - 0.0025 <= asleep_until <= 0.1 - 0.002 + 1e-9
    assert fake.naps[-1] == 0 and fake.naps.count(0) >= 3


def test_a_wall_clock_without_spin_sleeps_to_the_deadline(monkeypatch):
    fake = FakeTime()
    monkeypatch.setattr(clock_mod._time, "sleep", fake.sleep)
    WallClock(1.0, monotonic=fake.monotonic).wait_until(0.1)
    assert 0 not in fake.naps


def test_a_negative_spin_is_refused():
    with pytest.raises(ValueError, match="spin must not be negative"):
        WallClock(spin=-1)


def test_realtime_is_for_this_process_not_for_the_ones_it_starts():
    child = textwrap.dedent("""
        import os, subprocess, sys
        from scarab.runtime.realtime import enter_realtime
        refused = enter_realtime()
        if refused:
            print("refused", refused)
        else:
            me = os.sched_getscheduler(0)
            kid = subprocess.run([sys.executable, "-c", "import os; print(os.sched_getscheduler(0))"],
                                 capture_output=True, text=True).stdout.strip()
            print("fifo" if me & ~os.SCHED_RESET_ON_FORK == os.SCHED_FIFO else me,
                  os.sched_getparam(0).sched_priority, "child", kid)
    """)
    out = subprocess.run([sys.executable, "-c", child], cwd=ROOT, capture_output=True, text=True,
                         timeout=60).stdout.split()
    if out[0] == "refused":  # not root, no rtprio: the run goes on, and says how to allow it
        assert "not allowed to run at real-time priority 20" in " ".join(out)
        assert "/etc/security/limits.conf" in " ".join(out)
    else:
        assert out == ["fifo", str(PRIORITY), "child", str(os.SCHED_OTHER)]


def scarab(*args):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


def test_realtime_on_simulated_time_is_a_usage_error():
    r = scarab("run", "specs/simple_wanderer.yaml", "--sim", "worlds/arena.yaml", "--duration", "1",
               "--realtime", "--quiet")
    assert r.returncode == 2, r.stderr
    assert "--realtime is for runs on the wall clock, and this one runs on simulated time" in r.stderr
    assert "give --speed 1" in r.stderr


def test_a_realtime_run_at_real_time_runs_to_its_end():
    r = scarab("run", "specs/simple_wanderer.yaml", "--sim", "worlds/arena.yaml", "--duration", "1",
               "--speed", "1", "--realtime", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "run ended (duration) at t=1.000s" in r.stderr
    if os.geteuid() != 0:
        assert "warning: --realtime: not allowed" in r.stderr
