"""Latency from a sensor reply arriving to the motor command leaving, on loopback TCP.

Runs the fake robot (bench/khepera_fakerobot.py) in its own process, then:

* ``scarab``: Engine + KheperaSource + a hand-written controller whose motors change
  on every reading; the transport is wrapped to stamp the moment the ``n`` reply's
  bytes are returned by the port and the moment the ``D`` line is handed to it.  The
  link runs in the engine's thread (the socket is in the engine's ``select``);
* ``thread``: the same with the port's descriptor hidden, so a reader thread reads
  and posts each reading to the engine (the ``loop://`` / ``rfc2217://`` path);
* ``baseline``: one thread, pyserial's socket port, read the reply, parse it, write
  ``D`` (no engine, no threads): the floor on this machine, measured in the same run.

Usage: ``python bench/khepera_latency.py [SECONDS]`` (default 10 per Scarab run; polls
every 5 ms).
"""
from __future__ import annotations

import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource, _open_transport  # noqa: E402
from scarab.khepera.transport import Transport  # noqa: E402
from scarab.runtime.clock import WallClock  # noqa: E402
from scarab.runtime.engine import Engine  # noqa: E402

clock = time.perf_counter


class Stamped:
    """A Transport wrapper that pairs each ``n`` arrival with the next ``D`` write."""

    def __init__(self, inner: Transport, samples: list[float], expose_fd: bool = True) -> None:
        self.inner, self.samples, self.arrived = inner, samples, None
        self.expose_fd = expose_fd

    def fileno(self) -> int | None:
        return self.inner.fileno() if self.expose_fd else None

    def read_ready(self) -> bytes:
        data = self.inner.read_ready()
        if b"n," in data:
            self.arrived = clock()
        return data

    def read_some(self, wait: float) -> bytes:
        data = self.inner.read_some(wait)
        if b"n," in data:
            self.arrived = clock()
        return data

    def write(self, data: bytes) -> None:
        if data[:2] == b"D," and self.arrived is not None:
            self.samples.append(clock() - self.arrived)
            self.arrived = None
        self.inner.write(data)

    def close(self) -> None:
        self.inner.close()


class Alternate:
    """Reads ``infrared``; the motors change on every reading, so every reading sends D."""

    inputs = {"infrared": "List Int"}

    def start(self, now):
        return []

    def push(self, name, value, now):
        return [("motors", {"left": 2 + value[0] % 2, "right": 2})]

    def next_due(self):
        return None

    def fire_due(self, now):
        return []


def scarab_run(port: int, seconds: float, threaded: bool = False) -> tuple[list[float], dict]:
    samples: list[float] = []
    cfg = RobotConfig(port=f"socket://127.0.0.1:{port}", poll_ms=5)
    src = KheperaSource(cfg, transport=lambda c: Stamped(_open_transport(c), samples,
                                                        expose_fd=not threaded))
    Engine(Alternate(), [src], WallClock()).run(seconds)
    assert src._threaded == threaded
    return samples, src.stats.as_dict()


def baseline_run(port: int, n: int) -> list[float]:
    tx = Transport(f"socket://127.0.0.1:{port}")
    samples = []
    for _ in range(n):
        tx.write(b"N\n")
        data = b""
        while not data.endswith(b"\n"):
            data += tx.read_some(1.0)
        t0 = clock()
        v = [int(x) for x in data.split(b"\r")[0].split(b",")[1:]]
        tx.write(b"D,%d,2\n" % (2 + v[0] % 2))
        samples.append(clock() - t0)
        while not tx.read_some(1.0).endswith(b"\n"):
            pass
        time.sleep(0.005)
    tx.close()
    return samples


def describe(samples: list[float]) -> str:
    s = sorted(samples)
    p99 = s[min(len(s) - 1, int(0.99 * len(s)))]
    return (f"n={len(s)} median={statistics.median(s) * 1e6:.0f} us "
            f"p99={p99 * 1e6:.0f} us max={s[-1] * 1e6:.0f} us")


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    fake = subprocess.Popen([sys.executable, str(ROOT / "bench" / "khepera_fakerobot.py")],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        port = int(fake.stdout.readline())
        samples, stats = scarab_run(port, seconds)
        threaded, _ = scarab_run(port, seconds, threaded=True)
        base = baseline_run(port, len(samples))
    finally:
        fake.stdin.close()
        fake.wait(5)
    print(f"machine: {platform.machine()} {platform.processor() or ''} "
          f"python {platform.python_version()} {platform.system()} {platform.release()}")
    print(f"scarab   (reply arrives -> D leaves): {describe(samples)}")
    print(f"thread   (same, reader thread -> engine): {describe(threaded)}")
    print(f"baseline (same, one thread, no engine): {describe(base)}")
    print(f"link stats: sent={stats['sent']} replies={stats['replies']} errors={stats['errors']}")


if __name__ == "__main__":
    main()
