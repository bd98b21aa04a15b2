"""Map persistence (report 3.7): --map reads and saves every 5 s of the run and at its end,
atomically; --mapro only reads; a bad map is a located error before anything moves."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scarab.compiler import compile_file
from scarab.lib.points import parse
from scarab.runtime.clock import VirtualClock
from scarab.runtime.engine import Engine
from scarab.runtime.mapfile import MapFileError, MapSaver, read_map, write_map
from scarab.runtime.program import Program
from scarab.runtime.record import ScriptedSource
from scarab.runtime.watch import Watched

ROOT = Path(__file__).resolve().parent.parent

# a map of its own inputs: the saver's clock and file, without a robot
FED = """
    name: fed
    inputs:
      seen: "List (Float, Float)"
    signals:
      obstacles: {fold: seen, init: points_of(saved_map), step: "points_add(obstacles, seen)"}
    outputs:
      n: points_count(obstacles)
"""

MAPPED = """
    name: mapped
    use: [map]
    outputs:
      motors: "{left: 3, right: 2}"
      n: points_count(obstacles)
"""


def scarab(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def counts(stdout: str) -> list[int]:
    return [json.loads(x)["value"] for x in stdout.splitlines() if json.loads(x)["signal"] == "n"]


def test_a_map_written_reads_back_the_same_points(tmp_path):
    points = [(0.0, 0.0), (10.0, 20.0), (-1.5, 0.1), (1e20, -3.25e-7), (123.456789012345, -0.0)]
    path = tmp_path / "m.txt"
    write_map(str(path), points)
    assert path.read_text() == "0,0;10,20;-1.5,0.1;1e+20,-3.25e-07;123.456789012345,0"
    assert read_map(str(path), must_exist=True) == [(x, y + 0.0) for x, y in points]
    assert os.listdir(tmp_path) == ["m.txt"]  # no temporary file left behind
    write_map(str(path), [])
    assert (path.read_text(), read_map(str(path), must_exist=True)) == ("", [])


def test_the_saver_writes_at_each_5_s_of_the_run_clock_when_the_map_changed_and_at_the_end(
        tmp_path, spec_file, monkeypatch):
    from scarab.runtime import mapfile

    writes = []
    real_write = mapfile.write_map
    monkeypatch.setattr(mapfile, "write_map", lambda path, points: (writes.append(path), real_write(path, points)))
    path = tmp_path / "m.txt"
    path.write_text("1,1")
    program = Program(compile_file(spec_file(FED)).ir, constants={"": {"saved_map": [[1.0, 1.0]]}})
    saver = MapSaver(str(path), "obstacles")
    written = []
    real_fire, real_close = saver.fire, saver.close

    def fire(now):  # the file as each save leaves it, with the clock's time
        out = real_fire(now)
        writer = saver._writer
        if writer is not None:
            writer.join()  # the save is the writer thread's: wait for it here, to read the file
        written.append((now, path.read_text()))
        return out

    def close(reason):
        real_close(reason)
        written.append((engine.clock.now(), path.read_text()))
    saver.fire, saver.close = fire, close
    events = [(1.0, "seen", [(2.0, 2.0)]), (2.0, "seen", [(3.0, 3.0)]), (7.5, "seen", [(4.0, 4.0)]),
              (8.0, "seen", []), (21.0, "seen", [(5.0, 5.0)]), (21.5, "seen", [])]
    engine = Engine(Watched(program, ["obstacles"], saver.changed),
                    [ScriptedSource(events, "e", program.inputs), saver], VirtualClock())
    engine.run()
    assert written == [(5.0, "1,1;2,2;3,3"), (10.0, "1,1;2,2;3,3;4,4"), (25.0, "1,1;2,2;3,3;4,4;5,5"),
                       (25.0, "1,1;2,2;3,3;4,4;5,5")]  # nothing new from 10 to 20: no write; the end's
    assert len(writes) == 4


def test_a_save_during_the_run_never_holds_up_the_controllers_thread(tmp_path, monkeypatch):
    import threading

    from scarab.runtime import mapfile

    started, release, calls = threading.Event(), threading.Event(), []

    def slow_write(path, points):  # a large map on a slow disk
        calls.append((threading.current_thread().name, list(points)))
        started.set()
        release.wait(10)
    monkeypatch.setattr(mapfile, "write_map", slow_write)
    saver = MapSaver(str(tmp_path / "m.txt"), "obstacles")
    saver.changed(0.0, "obstacles", [(1.0, 1.0)])  # the start tick
    saver.changed(1.0, "obstacles", [(1.0, 1.0), (2.0, 2.0)])
    assert saver.next_due() == 5.0
    assert saver.fire(5.0) == [] and started.wait(10)
    # fire returned while the write still runs; a second save while it runs waits, the newest only
    saver.changed(6.0, "obstacles", [(3.0, 3.0)])
    saver.fire(10.0)
    saver.changed(11.0, "obstacles", [(4.0, 4.0)])
    saver.fire(15.0)
    writer = saver._writer
    release.set()
    writer.join(10)  # it writes what waited: the newest value only
    saver.close("duration")  # then the last value once more, in the closing thread
    assert calls == [("map:" + str(tmp_path / "m.txt"), [(1.0, 1.0), (2.0, 2.0)]),
                     ("map:" + str(tmp_path / "m.txt"), [(4.0, 4.0)]),
                     ("MainThread", [(4.0, 4.0)])]


def test_a_map_written_in_chunks_is_the_text_of_all_its_points(tmp_path):
    from scarab.lib.points import show
    from scarab.runtime.mapfile import CHUNK

    points = [(float(i), i / 3) for i in range(2 * CHUNK + 234)]
    write_map(str(tmp_path / "m"), points)
    assert (tmp_path / "m").read_text() == show(points)


def test_map_then_mapro_round_trip_through_runs(tmp_path, spec_file):
    spec = spec_file(MAPPED)
    path = tmp_path / "arena.map"
    first = scarab("run", spec, "--sim", "worlds/arena.yaml", "--duration", "30", "--map", str(path))
    assert first.returncode == 0, first.stderr
    n = counts(first.stdout)
    assert n[0] == 0 and n[-1] > 50  # it mapped walls, from nothing
    saved = read_map(str(path), must_exist=True)
    assert len(saved) == n[-1]
    # read-only: it starts from the map, adds what it sees, and never writes the file
    before = (path.read_bytes(), path.stat().st_mtime_ns)
    again = scarab("run", spec, "--sim", "worlds/arena.yaml", "--duration", "30", "--mapro", str(path),
                   "--record", str(tmp_path / "run.log"))
    assert again.returncode == 0, again.stderr
    assert counts(again.stdout)[0] == len(saved) and counts(again.stdout)[-1] == 2 * len(saved)
    assert (path.read_bytes(), path.stat().st_mtime_ns) == before
    # the recording keeps the map's points: its replay needs no map file
    path.unlink()
    rep = scarab("replay", str(tmp_path / "run.log"), "--check")
    assert (rep.returncode, rep.stdout) == (0, again.stdout), rep.stderr
    # read-write from an existing map: it goes on from it
    write_map(str(path), saved)
    third = scarab("run", spec, "--sim", "worlds/arena.yaml", "--duration", "30", "--map", str(path))
    assert third.returncode == 0, third.stderr
    assert len(read_map(str(path), must_exist=True)) == 2 * len(saved)


CHILD = """
import sys
from scarab.runtime.mapfile import write_map
folder, = sys.argv[1:]
v = 0
while True:
    v += 1
    for i in range(4):  # sizes differ between versions: a torn file would not parse as one
        write_map(f"{folder}/m{i}.txt", [(float(v), float(k)) for k in range(2000 + 997 * (v % 7))])
    print(v, flush=True)
"""


def test_a_kill_during_a_loop_of_writes_leaves_every_map_whole(tmp_path):
    for kill in range(6):
        proc = subprocess.Popen([sys.executable, "-c", CHILD, str(tmp_path)], cwd=ROOT, stdout=subprocess.PIPE,
                                text=True)
        for _ in range(2 + kill):  # let it write a few rounds, then kill it at a different moment each time
            assert proc.stdout.readline()
        time.sleep(0.003 * kill)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        proc.stdout.close()
        for i in range(4):
            points = parse((tmp_path / f"m{i}.txt").read_text()).items()
            v = points[0][0]
            assert points == [(v, float(k)) for k in range(2000 + 997 * (int(v) % 7))]


def test_a_killed_run_leaves_its_map_whole(tmp_path, spec_file):
    spec = spec_file(MAPPED)
    path = tmp_path / "m.txt"
    proc = subprocess.Popen([sys.executable, "-m", "scarab", "run", spec, "--sim", "worlds/arena.yaml", "--speed",
                             "20", "--duration", "600", "--map", str(path), "--quiet"], cwd=ROOT,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not path.exists() and time.monotonic() < deadline:  # the first save, at 5 s of the run (0.25 s here)
        time.sleep(0.05)
    time.sleep(0.6)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    proc.stderr.close()
    assert len(read_map(str(path), must_exist=True)) > 0


def test_a_bad_map_is_a_located_error_before_the_robot_moves(tmp_path, spec_file):
    spec = spec_file(MAPPED)
    bad = tmp_path / "bad.map"
    bad.write_text("0,0;10,20\n;30,x;40,50")
    for option in ("--map", "--mapro"):
        r = scarab("run", spec, "--sim", "worlds/arena.yaml", "--duration", "5", option, str(bad))
        assert (r.returncode, r.stdout) == (1, "")  # no motor command was given
        assert r.stderr == (f"{bad}:2:2: error: map entry 3 (character 11): 'x' is not a number (in '30,x'); "
                            "write each point as x,y\n"
                            "    ;30,x;40,50\n"
                            "     ^\n"
                            "  hint: a map is x,y pairs joined by ';', e.g. 0,0;10,20\n")
    bad.write_text("1,2;;3,4")
    with pytest.raises(MapFileError) as err:
        read_map(str(bad), must_exist=True)
    assert str(err.value) == (f"{bad}:1:5: map entry 2 (character 4): the entry is empty; "
                              "entries are x,y separated by ';' with none left blank")


def test_map_mistakes_are_said_before_the_run(tmp_path, spec_file):
    spec = spec_file(MAPPED)
    missing = tmp_path / "none.map"
    r = scarab("run", spec, "--sim", "worlds/arena.yaml", "--duration", "1", "--mapro", str(missing))
    assert (r.returncode, r.stdout, r.stderr) == (1, "", f"error: {missing}: no such map file\n  hint: --mapro reads "
                                                         "an existing map; --map FILE starts an empty one and writes it\n")
    nowhere = tmp_path / "no" / "dir.map"
    r = scarab("run", spec, "--sim", "worlds/arena.yaml", "--duration", "1", "--map", str(nowhere))
    assert (r.returncode, r.stdout, r.stderr) == (1, "", f"error: {nowhere}: the map's directory "
                                                         f"{nowhere.parent} does not exist\n")
    plain = spec_file("name: plain\noutputs: {motors: '{left: 1, right: 1}'}\n", name="plain.yaml")
    r = scarab("run", plain, "--sim", "worlds/arena.yaml", "--duration", "1", "--map", str(tmp_path / "m.map"))
    assert (r.returncode, r.stdout, r.stderr) == (
        2, "", f"error: --map {tmp_path / 'm.map'}: the spec has no 'obstacles' signal to save\n"
               "  hint: use the map library (use: [map]), or read a map without saving it with --mapro\n")
    assert not (tmp_path / "m.map").exists()
