"""``scarab sweep`` as a user runs it: exit codes, the summary, kill -9 and Ctrl-C then --resume, the bar, the plot."""
from __future__ import annotations

import os
import re
import signal
import struct
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: 60 runs of 40 s in the arena and the rooms: a few seconds, long enough to stop halfway
LONG = f"""\
name: long
spec: {ROOT}/specs/wanderer.yaml
params:
  near: [300, 1000]
worlds: [{ROOT}/worlds/arena.yaml, {ROOT}/worlds/rooms.yaml]
seeds: 15
duration: 40
expect:
  - contacts: {{max: 0}}
"""


def scarab(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def start(*args, cwd=ROOT):
    """``scarab`` in a process group of its own (its workers join it), as a shell starts a job."""
    return subprocess.Popen([sys.executable, "-m", "scarab", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def rows(path) -> list[str]:
    """The whole rows of a results file (a line cut short is not one)."""
    try:
        data = open(path, encoding="utf-8").read()
    except FileNotFoundError:
        return []
    return data.split("\n")[1:-1]


def wait_for_rows(path, n: int, proc, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while len(rows(path)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep made no rows"
        time.sleep(0.005)


def processes() -> dict[int, tuple[int, int, str]]:
    """Every process that runs now (a zombie waiting for its parent does not): pid to (parent, session, state)."""
    found = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = open(f"/proc/{pid}/stat").read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if fields[0] != "Z":
            found[int(pid)] = (int(fields[1]), int(fields[3]), fields[0])
    return found


def descendants(pid: int) -> list[int]:
    """The processes ``pid`` started, and theirs (the sweep's fork server and its workers)."""
    now, found, todo = processes(), [], [pid]
    while todo:
        parent = todo.pop()
        children = [p for p, (pp, _, _) in now.items() if pp == parent]
        found += children
        todo += children
    return found


def workers_of(proc, n: int, timeout: float = 60.0) -> list[int]:
    """The pids of the sweep's ``n`` workers once they run: the fork server's children, each leading a session."""
    deadline = time.monotonic() + timeout
    while True:
        now = processes()
        found = [p for p in descendants(proc.pid) if now.get(p, (0, 0, ""))[1] == p]
        if len(found) >= n:
            return found
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, f"no {n} workers: {descendants(proc.pid)}"
        time.sleep(0.01)


def wait_gone(pids: list[int], timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while alive := [p for p in pids if p in processes()]:
        assert time.monotonic() < deadline, f"processes left behind: {alive}"
        time.sleep(0.05)


def test_a_sweep_prints_its_summary_and_exits_1_when_a_run_fails(tmp_path):
    sweep = tmp_path / "near.yaml"
    sweep.write_text(LONG.replace("seeds: 15", "seeds: 2").replace("duration: 40", "duration: 25"))
    r = scarab("sweep", str(sweep), "-j", "2", cwd=tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    out = r.stdout.splitlines()
    assert out[0] == ("sweep long: 8 runs (2 param combinations x 2 worlds x 2 seeds), 25 s each, on 2 worker "
                      "processes; results: long.csv")
    assert out[1].split() == ["near", "runs", "passed", "distance_mm", "contacts", "contact_time", "runtime_errors"]
    assert out[2].split()[:3] == ["300", "4", "100%"] and out[3].split()[:3] == ["1000", "4", "50%"]
    assert re.fullmatch(r"8 of 8 runs: 6 passed, 2 failed; 8 made in [0-9.]+ s \([0-9.]+ runs/s\); "
                        r"results: long.csv and long.parquet", out[4]), out[4]
    assert len(out) == 5 and "\x1b" not in r.stdout  # no bar when stdout is not a terminal
    assert len(rows(tmp_path / "long.csv")) == 8
    again = scarab("sweep", str(sweep), cwd=tmp_path)
    assert again.returncode == 2 and again.stdout == ""
    assert again.stderr == ("error: long.csv exists\n  hint: --resume goes on with the runs it lacks; -o names "
                            "another file; delete it to start again\n")
    sweep.write_text(LONG.replace("near: [300, 1000]", "near: [300]").replace("seeds: 15", "seeds: 1"))
    ok = scarab("sweep", str(sweep), "-o", "ok.csv", cwd=tmp_path)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert ok.stdout.splitlines()[-1].startswith("2 of 2 runs: 2 passed, 0 failed;")


def test_a_wrong_sweep_file_is_an_error_with_its_place(tmp_path):
    sweep = tmp_path / "bad.yaml"
    sweep.write_text(LONG.replace("near: [300, 1000]", "neer: [300, 1000]"))
    r = scarab("sweep", str(sweep), cwd=tmp_path)
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr.splitlines() == [f"{sweep}:4:3: error: the spec has no param 'neer': did you mean 'near'?",
                                     "      neer: [300, 1000]", "      ^"]
    assert os.listdir(tmp_path) == ["bad.yaml"]  # no results file


def test_kill_9_mid_sweep_then_resume_gives_the_uninterrupted_table(tmp_path):
    sweep = tmp_path / "long.yaml"
    sweep.write_text(LONG)
    whole = scarab("sweep", str(sweep), "-o", "whole.csv", "-j", "2", cwd=tmp_path)
    assert whole.returncode == 1, whole.stderr  # near 1000 touches a wall in the arena
    cut = tmp_path / "cut.csv"
    proc = start("sweep", str(sweep), "-o", str(cut), "-j", "2", cwd=tmp_path)
    wait_for_rows(cut, 8, proc)
    left = descendants(proc.pid)  # its fork server and workers
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()
    wait_gone(left)  # they see the sweep gone and end themselves
    before = rows(cut)
    assert 8 <= len(before) < 60
    again = scarab("sweep", str(sweep), "-o", str(cut), "--resume", "-j", "2", cwd=tmp_path)
    assert again.returncode == 1, again.stderr
    assert again.stdout.splitlines()[1] == f"resumed: {len(before)} runs done before, {60 - len(before)} to make"
    counts = re.search(r"^60 of 60 runs: \d+ passed, \d+ failed;", whole.stdout, re.M).group(0)
    assert re.search(rf"^{counts} {60 - len(before)} made in ", again.stdout, re.M), again.stdout
    assert rows(cut)[:len(before)] == before  # kept as they were
    assert sorted(rows(cut)) == sorted(rows(tmp_path / "whole.csv"))  # none lost, none twice


#: a sweep whose runs never end (each sleeps), through the Python API: its workers are in the middle of a run
STUCK = f"""\
import sys, time
from scarab.sweep import LocalBackend, parse_sweep, prepare, run_sweep


def stuck(case, figures):
    time.sleep(600)


if __name__ == "__main__":
    plan = prepare(parse_sweep("spec: {ROOT}/specs/wanderer.yaml\\nworlds: [{ROOT}/worlds/arena.yaml]\\n"
                               "seeds: 4\\nduration: 10\\n"))
    run_sweep(plan, sys.argv[1], LocalBackend(2, runner=stuck))
"""


def test_kill_9_of_the_sweep_ends_its_workers_in_the_middle_of_a_run(tmp_path):
    (tmp_path / "stuck.py").write_text(STUCK)
    with open(tmp_path / "err.txt", "w") as err:  # a file: the workers would hold a pipe open
        proc = subprocess.Popen([sys.executable, "stuck.py", "r.csv"], cwd=tmp_path, stdout=err, stderr=err,
                                start_new_session=True)
    workers = workers_of(proc, 2)
    try:
        time.sleep(0.3)  # in their runs now: neither reads its pipe for ten minutes
        assert all(processes()[w][2] == "S" for w in workers)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        wait_gone(workers, timeout=10)  # their watch threads see the lifeline's end
    finally:
        for w in workers:  # the test failing: leave no process asleep behind it
            try:
                os.kill(w, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_ctrl_c_stops_the_workers_and_keeps_what_finished(tmp_path):
    sweep = tmp_path / "long.yaml"
    sweep.write_text(LONG)
    out = tmp_path / "r.csv"
    proc = start("sweep", str(sweep), "-o", str(out), "-j", "2", cwd=tmp_path)
    wait_for_rows(out, 5, proc)
    workers_of(proc, 2)  # each in a session of its own, so the terminal's Ctrl-C does not reach them
    left = descendants(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the processes of the terminal's session
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    wait_gone(left)  # the sweep stopped its workers itself
    done = rows(out)
    assert 5 <= len(done) < 60 and open(out, encoding="utf-8").read().endswith("\n")
    assert stderr.splitlines()[-1] == (f"interrupted: {len(done)} of 60 runs done; scarab sweep {sweep} "
                                       f"-o {out} --resume goes on")
    assert re.search(rf"^{len(done)} of 60 runs: ", stdout, re.M)
    again = scarab("sweep", str(sweep), "-o", str(out), "--resume", cwd=tmp_path)
    assert again.returncode == 1 and len(rows(out)) == 60 == len(set(rows(out)))


def test_a_terminal_gets_a_progress_bar(tmp_path, on_terminal):
    sweep = tmp_path / "long.yaml"
    sweep.write_text(LONG.replace("seeds: 15", "seeds: 6"))
    code, text = on_terminal([sys.executable, "-m", "scarab", "sweep", str(sweep), "-j", "2"], tmp_path, columns=120)
    assert code == 1
    assert "\x1b[?25l" in text  # a bar was drawn (the cursor hidden under it), and is gone at the end
    plain = re.sub(r"\x1b\[[0-9;?]*[a-zA-Z]", "", text)
    assert re.search(r" \d+/24 runs [0-9.]+ runs/s \d+ not passed \d+:\d\d:\d\d", plain), plain
    assert "24 of 24 runs: 18 passed, 6 failed" in plain


def test_plot_draws_a_sweep_s_results_by_the_file_s_kind(tmp_path):
    sweep = tmp_path / "two.yaml"
    sweep.write_text(LONG.replace("seeds: 15", "seeds: 1").replace("duration: 40", "duration: 25")
                     .replace("near: [300, 1000]", "near: [300, 1000]\n  side: [300, 400]"))
    assert scarab("sweep", str(sweep), "-o", "two.csv", cwd=tmp_path).returncode == 1
    for source, args in (("two.csv", []), ("two.parquet", ["--figure", "contact_time"])):
        p = scarab("plot", source, "-o", "two.png", *args, cwd=tmp_path)
        assert p.returncode == 0 and p.stdout == "wrote two.png\n", p.stderr
        png = (tmp_path / "two.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert struct.unpack(">II", png[16:24]) == (900, 500)  # the default size: IHDR's width and height
        os.remove(tmp_path / "two.png")
    sized = scarab("plot", "two.csv", "-o", "two.png", "--size", "640x400", cwd=tmp_path)
    assert sized.returncode == 0, sized.stderr
    assert struct.unpack(">II", (tmp_path / "two.png").read_bytes()[16:24]) == (640, 400)
    wrong = scarab("plot", "two.csv", "-o", "x.png", "--figure", "distance", cwd=tmp_path)
    assert wrong.returncode == 2
    assert wrong.stderr == ("error: --figure distance: the results have no such figure: did you mean "
                            "'distance_mm'?\n  hint: their figures: distance_mm, contacts, contact_time, "
                            "runtime_errors\n")
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    other = scarab("plot", "other.csv", "-o", "x.png", cwd=tmp_path)
    assert other.returncode == 1 and other.stderr.startswith("error: other.csv: not a sweep's results")
    assert not os.path.exists(tmp_path / "x.png")
