"""scarab run --help lists the robot options, grouped, with their defaults (issue 9, item 22)."""
from __future__ import annotations

import os
import re
import subprocess
import sys

from scarab.khepera.options import OPTIONS, help_text

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_run_help_ends_with_the_robot_options_and_their_defaults():
    r = subprocess.run([sys.executable, "-m", "scarab", "run", "--help"], cwd=ROOT, capture_output=True, text=True,
                       timeout=60, env=dict(os.environ, COLUMNS="100", TERM="dumb"))
    assert r.returncode == 0, r.stderr
    shown = [ln.strip() for ln in r.stdout.splitlines()]
    block = [ln.strip() for ln in help_text().splitlines()]
    start = shown.index(block[0])
    # expect: the whole block, as written, after the options scarab run parses itself
    assert shown[start:start + len(block)] == block
    assert shown.index("Robot options (docs/khepera.md). Defaults: the khepera profile's, then the") > \
        next(i for i, ln in enumerate(shown) if ln.startswith("│ --no-cache"))
    # the defaults are the shipped profiles' own (a row's default may go on the next line)
    rows = {}
    for ln in block:
        if ln.startswith("--"):
            rows[ln.split("  ")[0]] = ln
        elif ln.startswith("(default") and rows:
            rows[list(rows)[-1]] += " " + ln
    assert rows["--poll MS"].endswith("between requests; 0: it pushes (default 300 / 0)")
    assert rows["--silence-timeout MS"].endswith("the link is down after (default 1500 / 1000)")
    assert rows["--ir-max-accurate-dist MM"].endswith("readings trusted up to (default 40 / 50)")
    assert rows["--baud N"].endswith("bits per second (default 9600)")


def test_every_robot_option_is_in_the_help():
    text = help_text()
    for opt in OPTIONS:
        name = opt.replace("[N-]", "")  # --ir-[N-]lin-a: the common fit, and --ir-N-... per sensor
        assert re.search(rf"{re.escape(name)}\b", text), opt
    assert "--ir-N-lin-a ... --ir-N-exp-b" in text
