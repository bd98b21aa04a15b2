"""``scarab test`` as a user runs it: one line per scenario, exit codes, logs of failures, jobs, the bar."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap

from scarab.runtime.record import load_log

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WALL = re.compile(r" in [0-9.]+ s\]$")  # the wall time, the one figure that varies


def scarab(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_passing_scenarios_print_one_line_each_and_exit_0():
    r = scarab("test", "tests/scenarios/fsm_square.yaml", "tests/scenarios/click_counter.yaml")
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    assert [WALL.sub("", x) for x in lines[:2]] == [
        "PASS tests/scenarios/fsm_square.yaml: 2.0 mm from the start at the 4th time leg.mode became Edge "
        "(t=18.9 s) (within 10 mm); contacts 0 (at most 0) [30 s simulated, seed 1,",
        "PASS tests/scenarios/click_counter.yaml: click_count ended 2 (wanted 2); click_count changed 2 times "
        "(at most 2) [3.1 s simulated",
    ]
    assert re.fullmatch(r"2 passed: 33.1 s simulated in [0-9.]+ s", lines[2])
    assert len(lines) == 3 and "\x1b" not in r.stdout  # no bar when stdout is not a terminal


def test_a_failing_scenario_exits_1_and_its_log_replays_and_plots(tmp_path):
    broken = tmp_path / "square.yaml"
    text = open(os.path.join(ROOT, "specs", "fsm_square.yaml")).read()
    broken.write_text(text.replace("abs(wrap_angle(a - b))", "a - b - 2 * pi"))  # a turn never ends
    logs = tmp_path / "logs"
    r = scarab("test", "--spec", str(broken), "--logs", str(logs), "tests/scenarios/fsm_square.yaml")
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert WALL.sub("", lines[0]) == ("FAIL tests/scenarios/fsm_square.yaml: never came: the 4th time leg.mode "
                                      "became Edge: it did 1 of 4 times by the end (t=30.0 s) [30 s simulated, seed 1,")
    log = logs / "fsm_square.mcap"
    assert lines[1] == f"log of tests/scenarios/fsm_square.yaml: {log} (scarab plot {log} -o fsm_square.png)"
    assert re.fullmatch(r"0 passed, 1 failed: 30 s simulated in [0-9.]+ s", lines[2])
    read = load_log(str(log))
    assert read.end == 30.0 and read.truth and read.world["name"] == "empty"
    assert {name for _, name, _ in read.signals} >= {"position", "leg"}
    assert scarab("replay", str(log), "--check", "--quiet").returncode == 0
    png = tmp_path / "run.png"
    p = scarab("plot", str(log), "-o", str(png))
    assert p.returncode == 0, p.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_jobs_give_the_same_lines_in_the_same_order():
    files = ["tests/scenarios/wanderer_arena.yaml", "tests/scenarios/fsm_square_heading.yaml",
             "tests/scenarios/simple_wanderer_rooms.yaml"]
    one, two = scarab("test", *files), scarab("test", "--jobs", "2", *files)
    assert one.returncode == two.returncode == 0, one.stdout + two.stdout
    assert [WALL.sub("", x) for x in one.stdout.splitlines()[:3]] == \
        [WALL.sub("", x) for x in two.stdout.splitlines()[:3]]
    assert [x.split(":")[0] for x in two.stdout.splitlines()[:3]] == [f"PASS {f}" for f in files]


def test_a_directory_runs_its_scenarios_and_a_bad_one_is_an_error_not_the_end(tmp_path):
    (tmp_path / "a_bad.yaml").write_text("spec: x.yaml\nduration: 3\n")
    (tmp_path / "b_good.yaml").write_text(textwrap.dedent(f"""
        spec: {ROOT}/specs/click_counter.yaml
        duration: 2
        inputs: [{{t: 1, input: is_clicked, value: true}}]
        expect: [{{signal: {{name: click_count, final: 1}}}}]
        """))
    r = scarab("test", str(tmp_path))
    assert r.returncode == 1
    lines = r.stdout.splitlines()
    assert lines[:2] == [f"ERROR {tmp_path}/a_bad.yaml:",
                         f"{tmp_path}/a_bad.yaml:1:1: error: missing field 'expect' in the scenario"]
    assert WALL.sub("", next(x for x in lines if x.startswith("PASS"))) == \
        f"PASS {tmp_path}/b_good.yaml: click_count ended 1 (wanted 1) [1 s simulated"
    assert re.fullmatch(r"1 passed, 1 with errors: 1 s simulated in [0-9.]+ s", lines[-1])


def test_command_line_mistakes_exit_2():
    r = scarab("test", "tests/scenarios/nope.yaml")
    assert (r.returncode, r.stderr) == (2, "error: no such scenario file: tests/scenarios/nope.yaml\n")
    r = scarab("test", "--spec", "specs/nope.yaml", "tests/scenarios/fsm_square.yaml")
    assert (r.returncode, r.stderr) == (2, "error: --spec specs/nope.yaml: no such file\n")
    r = scarab("test", "--jobs", "0", "tests/scenarios/fsm_square.yaml")
    assert r.returncode == 2


def test_a_seed_for_every_scenario():
    a = scarab("test", "--seed", "5", "tests/scenarios/wanderer_arena.yaml")
    b = scarab("test", "tests/scenarios/wanderer_arena.yaml")
    assert a.returncode == b.returncode == 0
    assert "[120 s simulated, seed 5, in " in a.stdout and "[120 s simulated, seed 2, in " in b.stdout


def test_a_terminal_gets_a_progress_bar(on_terminal):
    code, text = on_terminal([sys.executable, "-m", "scarab", "test", "tests/scenarios/fsm_square.yaml",
                              "tests/scenarios/click_counter.yaml"], ROOT, timeout=60)
    assert code == 0
    # expect: the bar is drawn (and removed at the end), the lines are printed above it
    assert "scenarios" in text and "\x1b[?25l" in text
    assert "PASS tests/scenarios/fsm_square.yaml" in text and "2 passed" in text
