"""Events files, logs and plans that are wrong, damaged or hostile (issue 9, items 16-21):
each is refused with where and what, a replay ends, and a real bug gets a report of its own."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLICKS = os.path.join(ROOT, "specs", "click_counter.yaml")
EVENTS = os.path.join(ROOT, "specs", "click_counter.events.jsonl")


def scarab(*args, cwd=ROOT, env=None):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env=env)


def run_events(tmp_path, data: bytes | str, spec: str = CLICKS):
    ev = tmp_path / "ev.jsonl"
    ev.write_bytes(data.encode() if isinstance(data, str) else data)
    r = scarab("run", spec, "--inputs", str(ev))
    assert r.returncode == 1 and r.stdout == ""
    return r.stderr.replace(str(ev), "ev.jsonl")


# ---- 16: events files -------------------------------------------------------------------
@pytest.mark.parametrize("line, message", [
    ('{"t": 1' + "0" * 400 + ', "input": "is_clicked", "value": true}',
     "ev.jsonl:1: 't' must be a number of seconds >= 0, not a number of more than 40 digits"),
    ('{"t": 1' + "0" * 5000 + ', "input": "is_clicked", "value": true}',
     "ev.jsonl:1: a number of more than 4,300 digits (an Int has at most 4,000) (column 7)"),
    ('{"t": 1, "input": ["is_clicked"], "value": true}',
     "ev.jsonl:1: the spec has no input ['is_clicked'] (its inputs: is_clicked)"),
    ('{"t": 1, "input": "is_clicked", "value": ' + "[" * 100_000 + "]" * 100_000 + "}",
     "ev.jsonl:1: the JSON value nests more than 256 levels deep (column 297)"),
    ('{"t": 1, "input": "is_clicked", "value": true',  # an unterminated last line: where it ends
     "ev.jsonl:1: not JSON: it ends before its JSON does (column 46)"),
    ('{"t": 1, "input": "is_clicked", "value": true}\n{"t": 2, "input": "is_cl',  # cut inside a string
     "ev.jsonl:2: not JSON: a string starts here and is not closed (column 19)"),
    ('{"t": "1", "input": "is_clicked", "value": true}',
     "ev.jsonl:1: 't' must be a number of seconds >= 0, not '1'"),
])
def test_a_bad_events_line_says_where_and_what(tmp_path, line, message):
    assert run_events(tmp_path, line) == f"error: {message}\n"


def test_an_events_file_that_is_not_utf8(tmp_path):
    data = b'{"t": 1, "input": "is_clicked", "value": true}\n{"t": 2, "input": "is_clicked", "value": "\xff"}\n'
    assert run_events(tmp_path, data) == "error: ev.jsonl:2: this file is not UTF-8: byte 0xff cannot be read " \
                                         "(column 43)\n"


def test_values_past_their_limits(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text("name: s\ninputs: {f: Float, n: Int, xs: List Int, s: String}\noutputs: {y: n}\n")
    big = '{"t": 1, "input": "f", "value": 1' + "0" * 400 + "}"
    assert run_events(tmp_path, big, str(spec)) == (
        "error: ev.jsonl:1: input 'f': expected a Float, got a number of more than 40 digits\n")
    long = '{"t": 1, "input": "n", "value": ' + "9" * 4001 + "}"
    assert run_events(tmp_path, long, str(spec)) == (
        "error: ev.jsonl:1: input 'n': an Int has at most 4,000 digits, got a number of more than 40 digits\n")
    items = '{"t": 1, "input": "xs", "value": [' + ",".join(["1"] * 1_000_001) + "]}"
    assert run_events(tmp_path, items, str(spec)) == (
        "error: ev.jsonl:1: input 'xs': a list has at most 1,000,000 items, got 1,000,001\n")
    text = '{"t": 1, "input": "s", "value": "' + "a" * 1_000_001 + '"}'
    assert run_events(tmp_path, text, str(spec)) == (
        "error: ev.jsonl:1: input 's': a string has at most 1,000,000 characters, got 1,000,001\n")


@pytest.mark.timeout(20)
def test_a_fifo_or_a_device_as_events_is_refused_without_reading(tmp_path):
    fifo = tmp_path / "ev.jsonl"
    os.mkfifo(fifo)
    for path, kind in ((str(fifo), "a FIFO"), ("/dev/zero", "a device")):
        r = scarab("run", CLICKS, "--inputs", path)
        assert (r.returncode, r.stderr) == (1, f"error: cannot read {path}: it is {kind}, not a file\n"
                                               "  hint: give the events file as a file; it is read whole before "
                                               "anything runs\n")


def test_lines_past_their_limit():
    import io

    from scarab.files import FileError, lines

    with pytest.raises(FileError) as info:
        list(lines(io.BytesIO(b"short\n" + b"x" * 20 + b"\n"), limit=10))
    assert (info.value.message, info.value.line) == ("line 2 is longer than 10 bytes", 2)


# ---- 17, 19: a replay ends, and --check fails what it should ------------------------------
TICKING = "name: tick\nsignals:\n  t: {every: 1s}\noutputs: {t: t}\n"


def _record(tmp_path, spec_text: str = TICKING, *args) -> list[str]:
    spec = tmp_path / "spec.yaml"
    spec.write_text(spec_text)
    log = tmp_path / "run.log"
    r = scarab("run", str(spec), "--duration", "3", "--record", str(log), *args)
    assert r.returncode == 0, r.stderr
    return log.read_text().splitlines()


@pytest.mark.timeout(60)
def test_a_replay_of_timers_ends_where_the_run_did(tmp_path):
    lines = _record(tmp_path)
    assert json.loads(lines[-1]) == {"t": 3.0, "end": "duration"}
    r = scarab("replay", str(tmp_path / "run.log"), "--check", "-q")
    assert (r.returncode, r.stderr) == (0, "replay matches the recording: 3 outputs\n")


@pytest.mark.timeout(60)
def test_a_log_cut_short_replays_to_its_last_record_and_cannot_be_checked(tmp_path):
    lines = _record(tmp_path)
    cut = tmp_path / "cut.log"
    cut.write_text("\n".join(lines[:-2]) + "\n")  # the last output and the end are gone
    r = scarab("replay", str(cut), "-q")
    # expect: it ends (timers ran forever before), at the last record it has
    assert (r.returncode, r.stderr) == (0, f"warning: {cut} is cut short (it does not say where the run ended): "
                                           "replaying up to its last record, at t=2.000s\n"
                                           "replayed 0 input events, 2 outputs\n")
    r = scarab("replay", str(cut), "--check")
    assert (r.returncode, r.stderr) == (1, f"error: {cut}: the log does not say where the run ended: it is cut "
                                           "short, so it cannot be checked\n"
                                           "  hint: record the run again: a whole log ends with the end of its run\n")
    header = tmp_path / "header.log"
    header.write_text(lines[0] + "\n")  # a log truncated to its header: '0 outputs' passed before
    assert scarab("replay", str(header), "--check").returncode == 1


def test_an_event_for_an_input_the_plan_does_not_have_fails_the_check(tmp_path):
    log = tmp_path / "run.log"
    assert scarab("run", CLICKS, "--inputs", EVENTS, "--record", str(log)).returncode == 0
    lines = log.read_text().splitlines()
    extra = tmp_path / "extra.log"
    extra.write_text("\n".join([lines[0], '{"t": 0.1, "input": "nosuch", "value": 3}'] + lines[1:]) + "\n")
    r = scarab("replay", str(extra), "--check")
    assert (r.returncode, r.stderr) == (1, f"error: {extra}:2: the log's plan has no input 'nosuch' (its inputs: "
                                           "is_clicked): the log is damaged\n")


def test_a_log_records_only_the_inputs_the_program_takes(tmp_path):
    # a scripted source offers what its file has; a swap may drop an input: only taken ones are logged
    from scarab.compiler import compile_file
    from scarab.runtime.clock import VirtualClock
    from scarab.runtime.engine import Engine
    from scarab.runtime.record import Recorder, ScriptedSource, load_log

    plan = compile_file(CLICKS).ir
    from scarab.runtime.program import Program

    program = Program(plan)
    rec = Recorder(str(tmp_path / "r.log"), plan)
    engine = Engine(program, [ScriptedSource([(0.1, "is_clicked", True), (0.2, "other", 5)])], VirtualClock(),
                    [rec.output], rec)
    summary = engine.run(None)
    rec.close(summary.t_end, summary.reason)
    log = load_log(str(tmp_path / "r.log"))
    assert [(t, n) for t, n, _ in log.events] == [(0.1, "is_clicked")] and log.end == 0.2


# ---- 18: damaged logs -----------------------------------------------------------------------
def _damage(tmp_path, edit) -> str:
    log = tmp_path / "run.log"
    assert scarab("run", CLICKS, "--inputs", EVENTS, "--record", str(log)).returncode == 0
    lines = log.read_text().splitlines()
    header = json.loads(lines[0])
    out = edit(header, lines[1:])
    bad = tmp_path / "bad.log"
    bad.write_bytes(out if isinstance(out, bytes) else out.encode())
    r = scarab("replay", str(bad), "--check")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    return r.stderr.replace(str(bad), "bad.log")


def _with(header, rest):
    return "\n".join([json.dumps(header)] + rest) + "\n"


def test_a_log_whose_plan_was_edited(tmp_path):
    def edit(h, rest):
        h["plan"]["nodes"][1]["name"] = "zzz"
        return _with(h, rest)
    assert _damage(tmp_path, edit) == ("error: bad.log:1: the log's plan was changed after it was recorded (its "
                                       "digest does not match): the log is damaged\n")


@pytest.mark.parametrize("edit, message", [
    (lambda h, rest: _with({k: v for k, v in h.items() if k != "plan"}, rest),
     "bad.log:1: the log's header has no plan: the log is damaged"),
    (lambda h, rest: (h["plan"]["inputs"]["is_clicked"].pop("type"), _with(h, rest))[1],
     "bad.log:1: the log's plan is damaged (input 'is_clicked' has no type)"),
    (lambda h, rest: _with(h, ["42"] + rest), "bad.log:2: damaged line in log (not a JSON object)"),
    (lambda h, rest: _with(h, ['{"t": "1", "input": "is_clicked", "value": true}'] + rest),
     "bad.log:2: damaged line in log ('t' is '1', not a time in seconds)"),
    (lambda h, rest: _with(h, ['{"input": "is_clicked", "value": true}'] + rest),
     "bad.log:2: damaged line in log ('t' is None, not a time in seconds)"),
    (lambda h, rest: _with(h, ['{"t": 0.1, "input": "is_clicked"}'] + rest),
     "bad.log:2: expected true or false, got None"),
    (lambda h, rest: _with(h, ['{"t": 0.1, "input": 7, "value": true}'] + rest),
     "bad.log:2: damaged line in log (the input's name is 7)"),
    (lambda h, rest: _with(h, rest + ['{"t": 9, "output": "count", "value": 3}']),
     "bad.log:11: a record after the end of the run: the log is damaged"),
    (lambda h, rest: _with(h, rest[:-1] + ['{"t": 0.1, "end": "duration"}']),
     "bad.log:10: the run ends at 0.1 s, before its last input (1.3 s)"),
    (lambda h, rest: (_with(h, []).encode() + b'{"t": 1, "input": "is_clicked", "value": "\xff"}\n'),
     "bad.log:2: this file is not UTF-8: byte 0xff cannot be read (column 43)"),
    (lambda h, rest: _with(dict(h, signals="all"), rest), "bad.log:1: the log's header is damaged ('signals' is "
                                                          "'all')"),
])
def test_a_damaged_log_says_where_and_what(tmp_path, edit, message):
    assert _damage(tmp_path, edit) == f"error: {message}\n"


@pytest.mark.parametrize("constants, message", [
    ("axle", "bad.log:1: the log's header is damaged ('constants' is 'axle')"),
    ({"": 5}, "bad.log:1: the log's header is damaged (the constants of robot '' are 5)"),
    ({"": {"axle": "x"}}, "bad.log:1: the log's robot constants cannot be used: constant 'axle': expected a Float, "
                          "got 'x'"),
])
def test_a_log_whose_robot_constants_are_damaged(tmp_path, constants, message):
    spec = tmp_path / "c.yaml"
    spec.write_text("name: c\ninputs: {k: Int}\noutputs: {o: 'axle * float(k)'}\n")
    events = tmp_path / "c.jsonl"
    events.write_text('{"t": 0.1, "input": "k", "value": 2}\n')
    log = tmp_path / "run.log"
    assert scarab("run", str(spec), "--inputs", str(events), "--record", str(log)).returncode == 0
    lines = log.read_text().splitlines()
    header = json.loads(lines[0])
    assert header["constants"] == {"": {"axle": 53.0}}  # the run's, so a replay uses them
    bad = tmp_path / "bad.log"
    bad.write_text(_with(dict(header, constants=constants), lines[1:]))
    r = scarab("replay", str(bad))
    assert (r.returncode, r.stderr.replace(str(bad), "bad.log")) == (1, f"error: {message}\n")


# ---- 20: plan files ---------------------------------------------------------------------------
@pytest.mark.parametrize("data, message", [
    (b"null", "{p} is not a Scarab plan (make one with scarab build SPEC -o {p})"),
    (b"[1, 2]", "{p} is not a Scarab plan (make one with scarab build SPEC -o {p})"),
    (b'{"spec": "caf\xe9"}', "cannot read plan {p}: this file is not UTF-8: byte 0xe9 cannot be read "
                             "(line 1, column 14)"),
    (b"[" * 300 + b"]" * 300, "cannot read plan {p}: the JSON value nests more than 256 levels deep "
                              "(line 1, column 257)"),
])
def test_a_plan_file_that_is_not_a_plan(tmp_path, data, message):
    p = tmp_path / "x.plan.json"
    p.write_bytes(data)
    r = scarab("run", str(p))
    assert (r.returncode, r.stderr) == (1, "error: " + message.format(p=p) + "\n")


# ---- 21: a bug of Scarab's gets its own report ------------------------------------------------
def test_each_crash_has_a_report_of_its_own_and_says_where(tmp_path):
    env = dict(os.environ, TMPDIR=str(tmp_path))
    code = "from scarab.cli.exits import guarded\ndef bug():\n    raise ZeroDivisionError('a bug')\nguarded(bug)\n"
    paths = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", code, "run", "x.yaml"], cwd=ROOT, capture_output=True, text=True,
                           env=env, timeout=60)
        assert r.returncode == 70
        m = re.fullmatch(r"internal error: ZeroDivisionError: a bug\n  this is a bug in Scarab; the details are in "
                         r"(\S+)\n", r.stderr)
        assert m, r.stderr
        paths.append(m.group(1))
    # expect: two files, in $TMPDIR, each with the command and the traceback
    assert paths[0] != paths[1] and all(os.path.dirname(p) == str(tmp_path) for p in paths)
    text = open(paths[1], encoding="utf-8").read()
    assert text.startswith("scarab run x.yaml\npython ") and text.rstrip().endswith("ZeroDivisionError: a bug")
