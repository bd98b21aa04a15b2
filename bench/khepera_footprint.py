"""CPU time and memory of a 30-second headless run at 40 readings a second.

Six processes, one per row, run at the same time; five talk at the same time on loopback TCP to two fake robots
(bench/khepera_fakerobot.py, one answering polls, one pushing), whose CPU is not counted:

* ``scarab-poll``: Engine + KheperaSource asking for ``N`` every 25 ms (the robot's own
  refresh rate, as a real Khepera must be asked) + a wall-avoider; no compiler, no GUI;
  the link runs in the engine's thread (the socket's descriptor is in its ``select``);
* ``scarab-push``: the same with ``--poll 0`` against a second fake robot that pushes
  an ``n`` line every 25 ms, as the simulator server does in push mode;
* ``thread-poll``, ``thread-push``: the same two with the port's descriptor hidden,
  so the link runs as it does on ``loop://`` or ``rfc2217://`` (and as every link did
  before it could run in the engine's thread): a reader thread posting to the engine;
* ``baseline``: the same polling and motor commands from a bare single-threaded loop
  over a raw socket, in a fresh interpreter: the floor on this machine;
* ``wake-ups``: no I/O at all, only the process going to sleep and waking up as often
  as polling needs (twice per reading: the poll's timer, then the reply), in a
  ``select`` with a timeout: what waking up alone costs on this machine;
* ``interpreter``: ``python -c pass``'s memory.

Usage: ``python bench/khepera_footprint.py [SECONDS]`` (default 30).
"""
from __future__ import annotations

import json
import platform
import resource
import select
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def memory() -> dict[str, float]:
    """VmRSS, VmHWM (peak RSS) and VmSize of this process, in MB."""
    out = {}
    for line in Path("/proc/self/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM", "VmSize"):
            out[key] = int(value.split()[0]) / 1024.0
    return out


def cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def child_scarab(port: int, seconds: float, poll: str, threaded: bool) -> dict:
    sys.path.insert(0, str(ROOT))
    sys.path.insert(0, str(ROOT / "tests" / "data" / "khepera"))
    t_imports = cpu()
    from scarab.khepera.link import KheperaSource, _open_transport
    from scarab.khepera.options import robot_configs_from_args
    from scarab.runtime.clock import WallClock
    from scarab.runtime.engine import Engine
    from helpers import NoDescriptor  # the tests' wrapper: the port seen without its descriptor

    class WallAvoider:
        inputs = {"infrared": "List Int"}

        def start(self, now):
            return []

        def push(self, name, value, now):
            turn = max(value[2], value[3]) > 300
            return [("motors", {"left": -2 if turn else 2, "right": 2})]

        def next_due(self):
            return None

        def fire_due(self, now):
            return []

    (cfg,) = robot_configs_from_args(["--tcpip", f"127.0.0.1:{port}", "--poll", poll],
                                     [None]).values()
    opener = (lambda c: NoDescriptor(_open_transport(c))) if threaded else None
    src = KheperaSource(cfg, transport=opener)
    program = WallAvoider()
    t0 = cpu()
    summary = Engine(program, [src], WallClock()).run(seconds)
    t1 = cpu()
    stats = src.stats.as_dict()
    return {"run_cpu_s": t1 - t0, "import_cpu_s": t0 - t_imports, "events": summary.events,
            "sent": stats["sent"], "errors": stats["errors"], "threaded": src._threaded,
            **memory(),
            "modules": sorted(m for m in ("lark", "networkx", "typer", "pymunk", "pydantic",
                                          "yaml", "serial") if m in sys.modules)}


def child_baseline(port: int, seconds: float) -> dict:
    s = socket.create_connection(("127.0.0.1", port))
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    t0, start, events, sent, last = cpu(), time.monotonic(), 0, 0, None
    next_poll = start
    while time.monotonic() - start < seconds:
        time.sleep(max(0.0, next_poll - time.monotonic()))
        next_poll += 0.025
        s.sendall(b"N\n")
        sent += 1
        buf = b""
        while not buf.endswith(b"\n"):
            buf += s.recv(4096)
        v = [int(x) for x in buf.split(b"\r")[0].split(b",")[1:]]
        events += 1
        m = (-2 if max(v[2], v[3]) > 300 else 2, 2)
        if m != last:
            s.sendall(b"D,%d,%d\n" % m)
            last, sent = m, sent + 1
            while not s.recv(64).endswith(b"\n"):
                pass
    return {"run_cpu_s": cpu() - t0, "events": events, "sent": sent, **memory()}


def child_wakeups(seconds: float) -> dict:
    t0, n = cpu(), int(seconds * 80)  # 40 readings/s, two wake-ups each
    for _ in range(n):
        select.select([], [], [], 0.0125)
    return {"run_cpu_s": cpu() - t0, "events": n, "sent": 0, **memory()}


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        mode, port, seconds = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
        if mode == "baseline":
            print(json.dumps(child_baseline(port, seconds)))
        elif mode == "wake-ups":
            print(json.dumps(child_wakeups(seconds)))
        else:
            poll = "25" if mode.endswith("-poll") else "0"
            print(json.dumps(child_scarab(port, seconds, poll, mode.startswith("thread-"))))
        return
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 30.0
    script = str(ROOT / "bench" / "khepera_fakerobot.py")
    fakes = [subprocess.Popen([sys.executable, script, *extra], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) for extra in ([], ["25"])]
    try:
        polled, pushing = (f.stdout.readline().strip() for f in fakes)
        ports = {"scarab-poll": polled, "scarab-push": pushing, "thread-poll": polled,
                 "thread-push": pushing, "baseline": polled, "wake-ups": polled}
        kids = {m: subprocess.Popen([sys.executable, __file__, "--child", m, port, str(seconds)],
                                    stdout=subprocess.PIPE, text=True)
                for m, port in ports.items()}
        res = {m: json.loads(p.communicate()[0]) for m, p in kids.items()}
    finally:
        for f in fakes:
            f.stdin.close()
            f.wait(5)
    bare = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, %r); "
                           "from khepera_footprint import memory; print(memory())"
                           % str(ROOT / "bench")], capture_output=True, text=True).stdout
    print(f"machine: {platform.machine()} python {platform.python_version()} "
          f"{platform.system()} {platform.release()}; run of {seconds:g} s at 40 readings/s")
    for m, r in res.items():
        if m == "wake-ups":
            print(f"{m:11s}: cpu {r['run_cpu_s'] * 1000:.0f} ms for {r['events']} wake-ups and nothing else")
            continue
        print(f"{m:11s}: cpu {r['run_cpu_s'] * 1000:.0f} ms over the run, readings {r['events']}, "
              f"commands sent {r['sent']}, RSS {r['VmRSS']:.1f} MB (peak {r['VmHWM']:.1f}), "
              f"virtual {r['VmSize']:.0f} MB")
    s = res["scarab-poll"]
    print(f"scarab imports: cpu {s['import_cpu_s'] * 1000:.0f} ms; modules loaded: "
          f"{', '.join(s['modules'])}; link errors "
          f"{', '.join(str(res[m]['errors']) for m in res if m not in ('baseline', 'wake-ups'))}")
    print(f"interpreter alone: {bare.strip()}")


if __name__ == "__main__":
    main()
