"""A controller process for the signal tests: an Engine, a KheperaSource, a WallAvoider.

Usage: ``python run_child.py PORT_URL MODE`` with MODE ``forever`` (wait for SIGINT or
SIGTERM) or ``raise`` (the controller raises on its fifth reading).  Prints ``running``
once the first reading has gone through the controller.
"""
from __future__ import annotations

import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from helpers import WallAvoider  # noqa: E402

from scarab.khepera.config import RobotConfig  # noqa: E402
from scarab.khepera.link import KheperaSource  # noqa: E402
from scarab.runtime.clock import WallClock  # noqa: E402
from scarab.runtime.engine import Engine  # noqa: E402


def main() -> int:
    url, mode = sys.argv[1], sys.argv[2]
    # SIGTERM's default action kills the process on the spot; as SystemExit it unwinds
    # through the engine, which closes every source (and so sends D,0,0)
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))

    def announce(n: int) -> None:
        if n == 1:
            print("running", flush=True)

    program = WallAvoider(fail_after=5 if mode == "raise" else None, on_reading=announce)
    source = KheperaSource(RobotConfig(port=url, poll_ms=20, connect_timeout_ms=0))
    Engine(program, [source], WallClock()).run(duration=30.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
