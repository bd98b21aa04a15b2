"""The command line as a user runs it: exit codes, messages, files."""
from __future__ import annotations

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scarab(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_check_ok_and_failing(tmp_path):
    ok = scarab("check", "specs/click_counter.yaml", "specs/fsm_square.yaml")
    assert (ok.returncode, ok.stdout) == (0, "ok: 2 specs checked\n")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\noutputs:\n  y: 1 +\n")
    r = scarab("check", str(bad), "specs/click_counter.yaml")
    assert r.returncode == 1
    assert r.stderr.splitlines()[0] == f"{bad}:3:9: error: syntax error: the expression ends too early; expected an expression"
    assert r.stderr.splitlines()[-1] == "1 of 2 specs failed"
    assert "Traceback" not in r.stderr


def test_lint_strict_fails_on_warnings(tmp_path):
    spec = tmp_path / "w.yaml"
    spec.write_text("name: w\nparams: {unused: 1}\noutputs:\n  y: 2\n")
    assert scarab("lint", str(spec)).returncode == 0
    r = scarab("lint", "--strict", str(spec))
    assert r.returncode == 1
    assert r.stderr.splitlines()[0] == f"{spec}:2:10: error [W005]: param 'unused' is never used"


def test_graph_formats(tmp_path):
    r = scarab("graph", "specs/fsm_square.yaml", "--format", "mermaid")
    assert r.returncode == 0 and r.stdout.startswith("flowchart LR\n") and "n3 --> n4" in r.stdout
    r = scarab("graph", "specs/fsm_square.yaml", "--format", "dot")
    assert r.stdout.startswith('digraph "fsm-square" {')
    out = tmp_path / "g.svg"
    r = scarab("graph", "specs/fsm_square.yaml", "--format", "svg", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_text().lstrip().startswith(("<?xml", "<svg"))
    r = scarab("graph", "specs/fsm_square.yaml", "--format", "gif")
    assert r.returncode == 2 and "unknown format 'gif'" in r.stderr


def test_run_prints_output_events_and_replay_matches(tmp_path):
    log = tmp_path / "run.log"
    r = scarab("run", "specs/click_counter.yaml", "--inputs", "specs/click_counter.events.jsonl", "--record", str(log))
    assert r.returncode == 0, r.stderr
    lines = [json.loads(x) for x in r.stdout.splitlines()]
    assert lines[0] == {"t": 0.5, "signal": "count", "value": 1}
    assert [x["value"] for x in lines] == [1, 1, 2, 2]
    assert not os.path.exists(str(log) + ".part")
    rep = scarab("replay", str(log), "--check")
    assert rep.returncode == 0, rep.stderr
    assert rep.stdout == r.stdout
    assert "replay matches the recording: 4 outputs" in rep.stderr


def test_bad_events_file_says_where(tmp_path):
    ev = tmp_path / "ev.jsonl"
    ev.write_text('{"t": 0.1, "input": "is_clicked", "value": true}\n{"t": 0.2, "input": "is_clickd", "value": true}\n')
    r = scarab("run", "specs/click_counter.yaml", "--inputs", str(ev))
    assert r.returncode == 1
    assert r.stderr.strip() == f"error: {ev}:2: the spec has no input 'is_clickd' (its inputs: is_clicked)"


def test_schema_is_json_schema():
    r = scarab("schema")
    schema = json.loads(r.stdout)
    assert schema["title"] == "Scarab spec"
    assert {"name", "signals", "outputs", "params", "inputs", "use"} <= set(schema["properties"])
    assert "Fold" in schema["$defs"]


def test_run_a_compiled_plan(tmp_path):
    plan = tmp_path / "c.plan.json"
    assert scarab("build", "specs/click_counter.yaml", "-o", str(plan)).returncode == 0
    r = scarab("run", str(plan), "--inputs", "specs/click_counter.events.jsonl")
    assert [json.loads(x)["value"] for x in r.stdout.splitlines()] == [1, 1, 2, 2]


def test_a_plan_edited_after_it_was_built_is_refused(tmp_path):
    plan = tmp_path / "c.plan.json"
    assert scarab("build", "specs/simple_wanderer.yaml", "-o", str(plan)).returncode == 0
    data = json.loads(plan.read_text())
    data["params"][0]["expr"] = ["lit", [1, 2]]  # a near threshold that is a list, not an Int
    plan.write_text(json.dumps(data))
    r = scarab("run", str(plan), "--sim", "worlds/arena.yaml", "--duration", "1")
    # expect: refused before anything runs, with what to do; no traceback
    assert r.returncode == 1
    assert r.stderr == (f"error: {plan}: this plan was changed after it was compiled (its digest does not match); "
                        "compile the spec again (scarab build SPEC -o PLAN)\n")
    assert r.stdout == ""


def test_sim_runs_are_deterministic_and_seeded():
    args = ("run", "specs/simple_wanderer.yaml", "--sim", "worlds/arena.yaml", "--duration", "20")
    a, b = scarab(*args), scarab(*args)
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout and a.stdout.count("\n") == 801
    assert "robot: distance" in a.stderr



def test_sim_seed_changes_the_sensor_noise(tmp_path):
    spec = tmp_path / "ir.yaml"
    spec.write_text("name: ir\noutputs:\n  ir: infrared\n  light: light\n")
    args = ("run", str(spec), "--sim", "worlds/dead_end.yaml", "--duration", "5")
    a, b, c = scarab(*args), scarab(*args), scarab(*args, "--seed", "99")
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout
    assert c.stdout != a.stdout


def test_two_robots_driven_by_one_spec():
    r = scarab("run", "specs/two_wanderers.yaml", "--sim", "worlds/duo.yaml", "--duration", "10")
    assert r.returncode == 0, r.stderr
    names = {json.loads(x)["signal"] for x in r.stdout.splitlines()}
    assert names == {"west.motors", "east.motors"}
    west = [ln for ln in r.stderr.splitlines() if ln.strip().startswith("west:")]
    east = [ln for ln in r.stderr.splitlines() if ln.strip().startswith("east:")]
    assert west and east and "distance 0.000 m" not in west[0] + east[0]


def test_a_function_that_fails_to_type_is_reported_not_crashed(tmp_path):
    spec = tmp_path / "f.yaml"
    spec.write_text("name: f\nfunctions:\n  g: \\x -> x + True\noutputs:\n  y: g(1)\n")
    r = scarab("check", str(spec))
    assert r.returncode == 1
    assert r.stderr.splitlines()[0] == f"{spec}:3:12: error: type mismatch: '+' works on numbers (Int or Float), but these are Bool"


def test_unreachable_robot_is_an_error_not_a_crash():
    r = scarab("run", "specs/simple_wanderer.yaml", "--tcpip", "127.0.0.1:1", "--duration", "1")
    assert r.returncode == 1
    assert r.stderr.startswith("error: ") and "127.0.0.1:1" in r.stderr and "Traceback" not in r.stderr


def test_run_over_tcp_against_the_simulator_server():
    from scarab.sim import load_world
    from scarab.sim.server import KheperaServer

    server = KheperaServer(load_world(os.path.join(ROOT, "worlds/arena.yaml")), host="127.0.0.1", port=0, speed=1.0)
    port = server.start()
    try:
        r = scarab("run", "specs/simple_wanderer.yaml", "--tcpip", f"127.0.0.1:{port}", "--poll", "50", "--duration", "1.5")
    finally:
        truth = server.truth()
        server.stop()
    assert r.returncode == 0, r.stderr
    motors = [json.loads(x) for x in r.stdout.splitlines()]
    assert motors and all(m["signal"] == "motors" for m in motors)
    assert "run ended (duration)" in r.stderr
    # expect: the simulated robot moved, and was stopped at the end of the run
    assert truth[0].distance_mm > 5


def test_exit_codes_one_per_kind_of_error(tmp_path):
    # expect: a wrong command line is 2 with the message and what to do
    r = scarab("run", "specs/click_counter.yaml", "--param", "oops")
    assert (r.returncode, r.stderr) == (2, "error: --param takes name=value, not 'oops'\n")
    r = scarab("run", "specs/click_counter.yaml")
    assert r.returncode == 2
    assert r.stderr.startswith("error: this spec reads inputs (")
    assert r.stderr.endswith("\n  hint: give --inputs EVENTS.jsonl, --sim WORLD, or a robot "
                             "(--serial PORT / --tcpip HOST:PORT)\n")
    r = scarab("run", "specs/simple_wanderer.yaml", "--tcpip", "127.0.0.1:1", "--no-such-option", "1")
    assert r.returncode == 2
    assert r.stderr.splitlines()[-1] == ("  hint: scarab run --help lists the robot options "
                                         "(scarab run SPEC --serial PORT, --tcpip HOST:PORT, ...)")
    # expect: a wrong input file is 1, with what is wrong
    plan = tmp_path / "x.plan.json"
    plan.write_text("{not json")
    r = scarab("run", str(plan))
    assert r.returncode == 1
    assert r.stderr == (f"error: cannot read plan {plan}: not JSON: Expecting property name enclosed in double "
                        "quotes (line 1, column 2)\n")
    r = scarab("run", "specs/simple_wanderer.yaml", "--sim", str(tmp_path / "none.yaml"))
    assert (r.returncode, r.stderr) == (1, f"error: cannot read world file {tmp_path / 'none.yaml'}: "
                                           "No such file or directory\n")
