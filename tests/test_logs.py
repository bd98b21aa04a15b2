"""JSON-lines logs: the world and ground truth beside the inputs, chosen signals, the run's end."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest

from scarab.cli.runner import RunOptions, recorded_signals, replay, run_spec
from scarab.compiler import compile_file
from scarab.errors import UsageError
from scarab.runtime.clock import VirtualClock
from scarab.runtime.engine import Engine
from scarab.runtime.record import LOG_VERSION, ScriptedSource, load_log
from scarab.runtime.values import to_json
from scarab.runtime.watch import Watched, known_signals
from scarab.sim import World, load_world

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scarab(*args):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


def record(tmp_path, spec="specs/fsm_square.yaml", world="worlds/arena.yaml", duration=5.0, name="run.log",
           **kw) -> str:
    log = str(tmp_path / name)
    code = run_spec(RunOptions(spec=os.path.join(ROOT, spec), sim=os.path.join(ROOT, world) if world else None,
                               duration=duration, record=log, quiet=True, **kw))
    assert code == 0
    return log


def outputs_of(log) -> list:
    got = []
    replay(log, [lambda t, n, v: got.append((t, n, to_json(v)))])
    return got


def test_a_sim_log_carries_the_world_and_the_truth_at_every_refresh(tmp_path, capsys):
    log = load_log(record(tmp_path))
    summary = capsys.readouterr().err
    world = load_world(os.path.join(ROOT, "worlds/arena.yaml"))
    entry = log.world
    # expect: the world itself, whole, so the log needs no world file to be drawn or understood
    assert (entry["name"], entry["seed"], entry["file"]) == ("arena", 2, os.path.join(ROOT, "worlds/arena.yaml"))
    assert World.model_validate(entry["world"]).model_dump() == world.model_dump()
    assert entry["drawing"]["arena"] == [1500.0, 1000.0]
    assert len(entry["drawing"]["polygons"]) == 3 and len(entry["drawing"]["segments"]) == 4 + 1
    assert log.header["truth"]["robots"] == [{"label": "robot", "index": 0, "spec_robot": ""}]
    # expect: one sample at each 25 ms refresh, at the refresh's time, from the true start on
    times = [t for t, _, _ in log.truth]
    assert times == [i / 40 for i in range(201)]
    t0, label, first = log.truth[0]
    assert (label, first["x"], first["y"], first["heading"]) == ("robot", 200.0, 700.0, 0.0)
    last = log.truth[-1][2]
    assert f"final pose x={last['x']:.1f} mm y={last['y']:.1f} mm heading={math.degrees(last['heading']):.1f} deg" in summary
    assert f"distance {last['distance_mm'] / 1000:.3f} m, collisions {last['contacts']}" in summary
    # expect: the run's end, so replay stops where the run did
    assert (log.end, log.end_reason) == (5.0, "duration")


def test_truth_is_never_an_input_replay_is_the_same_without_it(tmp_path):
    path = record(tmp_path)
    bare = tmp_path / "bare.log"
    with open(path) as src, open(bare, "w") as dst:
        header = json.loads(src.readline())
        for key in ("world", "truth", "signals"):
            header.pop(key)
        dst.write(json.dumps(header) + "\n")
        kept = [ln for ln in src if '"input"' in ln or '"output"' in ln]
        dst.writelines(kept)
    full = load_log(path)
    assert full.truth and len(full.outputs) == 201
    assert outputs_of(full) == outputs_of(load_log(str(bare))) == [tuple(x) for x in full.outputs]
    r = scarab("replay", path, "--check", "--quiet")
    assert (r.returncode, r.stderr) == (0, "replay matches the recording: 201 outputs\n")


def test_contacts_are_in_the_truth(tmp_path, spec_file):
    spec = spec_file("name: ram\noutputs:\n  motors: {left: 8, right: 8}\n", "ram.yaml")
    log = load_log(record(tmp_path, spec=spec, world="worlds/dead_end.yaml", duration=6))
    samples = [s for _, _, s in log.truth]
    assert samples[0]["contacts"] == 0 and samples[-1]["contacts"] >= 1
    # expect: in contact, the counter of seconds grows by one refresh per refresh
    touching = [b["contact_time"] - a["contact_time"] for a, b in zip(samples, samples[1:])]
    assert touching[-1] == pytest.approx(0.025)
    assert all(d >= 0 for d in touching)


def test_logs_of_the_first_format_still_replay(tmp_path):
    # a log as Scarab wrote it before the truth: the header, then inputs and outputs only
    plan = compile_file(os.path.join(ROOT, "specs/click_counter.yaml")).ir
    old = tmp_path / "old.log"
    lines = [{"scarab_log": 1, "plan": plan, "params": {}},
             {"t": 0.5, "input": "is_clicked", "value": True}, {"t": 0.5, "output": "count", "value": 1},
             {"t": 1.0, "input": "is_clicked", "value": False}, {"t": 1.0, "output": "count", "value": 1}]
    old.write_text("".join(json.dumps(x) + "\n" for x in lines))
    log = load_log(str(old))
    assert (log.world, log.truth, log.signals, log.end) == (None, [], [], None)
    r = scarab("replay", str(old), "--check")
    assert r.returncode == 0, r.stderr
    assert r.stdout == '{"t": 0.5, "signal": "count", "value": 1}\n{"t": 1.0, "signal": "count", "value": 1}\n'


def test_a_log_from_a_newer_scarab_or_not_a_log_is_refused_with_where(tmp_path):
    newer = tmp_path / "newer.log"
    newer.write_text(json.dumps({"scarab_log": LOG_VERSION + 1, "plan": {}}) + "\n")
    r = scarab("replay", str(newer))
    assert (r.returncode, r.stderr) == (1, f"error: {newer}:1: this log was written by a newer Scarab "
                                           f"(log version {LOG_VERSION + 1}; this one reads version 1): "
                                           "upgrade Scarab to read it\n")
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    r = scarab("replay", str(text))
    assert (r.returncode, r.stderr) == (1, f"error: {text}:1: not a Scarab log "
                                           f"(record one with 'scarab run ... --record {text}')\n")
    good = record(tmp_path, duration=0.1)
    lines = open(good).read().splitlines()
    damaged = tmp_path / "damaged.log"
    damaged.write_text("\n".join(lines[:3] + ['{"t": 0.05, "input": "wheels_mm", "val'] + lines[3:]) + "\n")
    r = scarab("replay", str(damaged))
    assert (r.returncode, r.stderr) == (1, f"error: {damaged}:4: damaged line in log (not JSON: it ends before "
                                           "its JSON does, column 39)\n")
    damaged.write_text("\n".join(lines[:2] + ['{"input": "wheels_mm", "value": 1}']) + "\n")
    r = scarab("replay", str(damaged))
    assert (r.returncode, r.stderr) == (1, f"error: {damaged}:3: damaged line in log ('t' is None, "
                                           "not a time in seconds)\n")


def test_record_signals_chooses_what_is_written_beside_the_inputs(tmp_path):
    plan = compile_file(os.path.join(ROOT, "specs/fsm_square.yaml")).ir
    assert known_signals(plan) == ["position", "wheels_mm_diff"]
    assert recorded_signals(plan, None) == ["position", "wheels_mm_diff"]
    assert recorded_signals(plan, "leg, position") == ["leg", "position"]
    assert recorded_signals(plan, "all") == ["wheels_mm_last", "wheels_mm_diff", "position", "leg"]
    assert recorded_signals(plan, "none") == []
    with pytest.raises(UsageError) as err:
        recorded_signals(plan, "leg,speed")
    assert str(err.value) == ("--record-signals: the plan has no signal 'speed' "
                              "(its signals: wheels_mm_last, wheels_mm_diff, position, leg)")
    log = load_log(record(tmp_path, record_signals="leg", duration=20, params={"edge": "200.0"}))
    assert log.header["signals"] == ["leg"]
    assert {n for _, n, _ in log.signals} == {"leg"}
    # expect: the value at the start, then only the changes: 200 mm at 24 mm/s, a quarter turn, ...
    assert log.signals[0] == (0.0, "leg", {"mode": "Edge", "start": [0.0, 0.0, 0.0]})
    assert [(t, v["mode"]) for t, _, v in log.signals] == [(0.0, "Edge"), (8.35, "Turn"), (10.975, "Edge"),
                                                         (19.325, "Turn")]
    r = scarab("run", "specs/fsm_square.yaml", "--sim", "worlds/arena.yaml", "--duration", "1",
               "--record", str(tmp_path / "x.log"), "--record-signals", "speed")
    assert r.returncode == 2
    assert r.stderr.startswith("error: --record-signals: the plan has no signal 'speed' (its signals: ")
    assert r.stderr.endswith("\n  hint: name signals with commas, or give all or none\n")
    assert not os.path.exists(tmp_path / "x.log") and not os.path.exists(tmp_path / "x.log.part")
    r = scarab("run", "specs/fsm_square.yaml", "--sim", "worlds/arena.yaml", "--record-signals", "leg")
    assert (r.returncode, r.stderr) == (2, "error: --record-signals needs --record LOG "
                                           "(the signals are written into the log)\n")


def test_a_log_that_cannot_be_written_is_refused_before_the_run(tmp_path):
    where = tmp_path / "no" / "such" / "run.mcap"
    r = scarab("run", "specs/fsm_square.yaml", "--sim", "worlds/arena.yaml", "--duration", "1", "--record", str(where))
    assert (r.returncode, r.stdout) == (2, "")
    assert r.stderr == f"error: --record {where}: cannot write the log there: No such file or directory\n"


def test_watched_reports_changes_and_leaves_outputs_alone(spec_file):
    plan = compile_file(spec_file("""
        name: w
        inputs: {x: Int}
        signals:
          big: x > 2
          total: {fold: x, init: 0, step: total + x}
        outputs:
          y: total
    """)).ir
    events = [(0.1, "x", 1), (0.2, "x", 3), (0.3, "x", 0), (0.4, "x", 5)]

    def run(watch):
        from scarab.runtime.program import Program

        seen, outs = [], []
        program = Program(plan)
        runs = Watched(program, watch, lambda t, n, v: seen.append((t, n, v))) if watch else program
        Engine(runs, [ScriptedSource(events, "t", program.inputs)], VirtualClock(),
               [lambda t, n, v: outs.append((t, n, v))]).run(None)
        return seen, outs

    seen, outs = run(["big", "total"])
    assert seen == [(0.0, "big", False), (0.0, "total", 0), (0.1, "total", 1), (0.2, "big", True),
                    (0.2, "total", 4), (0.3, "big", False), (0.4, "big", True), (0.4, "total", 9)]
    assert outs == run([])[1]


def test_replay_stops_where_the_run_ended_so_timers_end_too(tmp_path, spec_file):
    spec = spec_file("name: tick\nsignals:\n  tick: {every: 0.5}\n  n: {count: tick}\noutputs:\n  n_out: n\n")
    log = str(tmp_path / "tick.log")
    r = scarab("run", spec, "--duration", "3", "--record", log)
    assert r.returncode == 0, r.stderr
    rep = scarab("replay", log, "--check")
    assert (rep.returncode, rep.stderr) == (0, "replay matches the recording: 6 outputs\n")
    assert rep.stdout == r.stdout
