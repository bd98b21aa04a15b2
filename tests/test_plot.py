"""scarab plot: the map, the true and odometry paths, contacts; what a log without truth lacks."""
from __future__ import annotations

import json
import math
import os
import struct
import subprocess
import sys

import pytest
from matplotlib.collections import PolyCollection

from scarab.cli.plot import figure
from scarab.cli.runner import RunOptions, run_spec
from scarab.runtime.record import load_log

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAPPER = os.path.join(ROOT, "tests", "data", "logs", "mapper.yaml")
RAM = "name: ram\nuse: [odometry]\noutputs:\n  motors: {left: 8, right: 8}\n"


def scarab(*args):
    return subprocess.run([sys.executable, "-m", "scarab", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)


def record(path, spec, world, duration, inputs=None) -> str:
    code = run_spec(RunOptions(spec=spec, sim=os.path.join(ROOT, world) if world else None, inputs=inputs,
                               duration=duration, record=str(path), quiet=True))
    assert code == 0
    return str(path)


def png_size(path) -> tuple[int, int]:
    data = open(path, "rb").read(24)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def lines(ax) -> dict:
    return {ln.get_label(): ln for ln in ax.get_lines() if not ln.get_label().startswith("_")}


def test_a_simulated_run_shows_walls_true_path_odometry_and_the_contact(tmp_path, spec_file):
    log = load_log(record(tmp_path / "ram.log", spec_file(RAM, "ram.yaml"), "worlds/dead_end.yaml", 8))
    fig, notes = figure(log)
    ax = fig.axes[0]
    assert notes == []
    assert ax.get_title() == "ram in world 'dead_end' (seed 5), 8.0 s"
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_aspect()) == ("x (mm)", "y (mm)", 1.0)
    drawn = lines(ax)
    assert {"true path", "odometry (position)", "contact (1)", "start", "end"} <= set(drawn)
    # expect: the true path is the truth, sample for sample
    truth = [s for _, _, s in log.truth]
    assert list(drawn["true path"].get_xdata()) == [s["x"] for s in truth]
    assert list(drawn["true path"].get_ydata()) == [s["y"] for s in truth]
    # expect: odometry starts at the true start and, wheels spinning against the wall, runs on through it
    ox, oy = drawn["odometry (position)"].get_xdata(), drawn["odometry (position)"].get_ydata()
    assert (ox[0], oy[0]) == (500.0, 560.0)
    assert truth[-1]["y"] < 800 < oy[-1]
    assert len(ox) == 321
    # expect: the contact is marked where the robot touched a wall: its centre within a radius of one
    walls = [c for c in ax.collections if isinstance(c, PolyCollection)]
    drawing = log.world["drawing"]
    assert len(walls) == 1 and len(walls[0].get_paths()) == len(drawing["segments"]) + len(drawing["polygons"])
    (cx,), (cy,) = drawn["contact (1)"].get_xdata(), drawn["contact (1)"].get_ydata()
    nearest = min(_to_segment(cx, cy, *s[:4]) - s[4] / 2 for s in drawing["segments"])
    assert nearest <= 35.0 + 1.0
    assert (drawn["start"].get_xdata()[0], drawn["start"].get_ydata()[0]) == (500.0, 560.0)
    legend = fig.axes[1].get_legend()
    assert legend.get_title().get_text() == ("robot: 0.20 m, 1 collision\n"
                                             f"odometry error at the end: {oy[-1] - truth[-1]['y']:.0f} mm")


def _to_segment(px, py, x1, y1, x2, y2) -> float:
    dx, dy = x2 - x1, y2 - y1
    k = max(0.0, min(1.0, ((px - x1) * dx + (py - y1) * dy) / (dx * dx + dy * dy)))
    return math.hypot(px - x1 - k * dx, py - y1 - k * dy)


def blank_band_under_the_map(png) -> bool:
    """True when the bottom sixth of the map's side of the picture is all white."""
    import matplotlib.image

    pixels = matplotlib.image.imread(str(png))
    h, w = pixels.shape[:2]
    return bool((pixels[h - h // 6:, : w * 3 // 4, :3] > 0.98).all())


def test_the_plot_command_writes_a_png_of_the_size_asked(tmp_path, spec_file):
    log = record(tmp_path / "ram.mcap", spec_file(RAM, "ram.yaml"), "worlds/dead_end.yaml", 3)
    out = tmp_path / "run.png"
    r = scarab("plot", log, "-o", str(out))
    assert (r.returncode, r.stdout, r.stderr) == (0, f"wrote {out}\n", "")
    # expect: 1000 wide and as tall as the map asks: no blank band under the map
    assert png_size(out)[0] == 1000
    assert not blank_band_under_the_map(out)
    r = scarab("plot", log, "-o", str(out), "--size", "640x480")
    assert r.returncode == 0 and png_size(out) == (640, 480)
    assert sorted(os.listdir(tmp_path)) == ["ram.mcap", "ram.yaml", "run.png"]


def test_mapped_obstacles_are_the_obstacles_signal_placed_on_the_map(tmp_path):
    log = load_log(record(tmp_path / "map.log", MAPPER, "worlds/arena.yaml", 40))
    fig, _ = figure(log)
    dots = lines(fig.axes[0])["mapped obstacles"]
    # the recorded signal is in the odometry frame; the robot starts at (200, 700) facing +x
    recorded = [v for _, name, v in log.signals if name == "obstacles"][-1]
    assert len(recorded) > 10
    assert list(dots.get_xdata()) == pytest.approx([200 + x for x, _ in recorded])
    assert list(dots.get_ydata()) == pytest.approx([700 + y for _, y in recorded])
    # expect: what the robot mapped lies on the map's walls (here: near the arena's and the boxes' sides)
    assert all(-10 <= x <= 1510 and -10 <= y <= 1010 for x, y in zip(dots.get_xdata(), dots.get_ydata()))


def test_the_targets_a_controller_was_given_are_crosses_on_the_map(tmp_path):
    events = tmp_path / "clicks.jsonl"
    events.write_text("\n".join(json.dumps(e) for e in [
        {"t": 1.0, "input": "mouse.click", "value": [450.0, -300.0]},
        {"t": 2.0, "input": "mouse.click", "value": [450.0, -300.0]},   # the same again: one cross
        {"t": 3.0, "input": "mouse.click", "value": [150.0, -600.0]},
        {"t": 4.0, "input": "keys.enter", "value": True}]) + "\n")      # cleared: Nothing, no cross
    log = load_log(record(tmp_path / "nav.log", os.path.join(ROOT, "specs", "navigator.yaml"),
                          "worlds/maze.yaml", 5, inputs=str(events)))
    fig, _ = figure(log)
    crosses = lines(fig.axes[0])["targets"]
    # the map frame is odometry's: the maze's robot starts at (75, 75) facing +y
    assert list(crosses.get_xdata()) == pytest.approx([375.0, 675.0])
    assert list(crosses.get_ydata()) == pytest.approx([525.0, 225.0])


def test_a_log_without_truth_draws_odometry_only_and_says_so(tmp_path):
    events = tmp_path / "wheels.jsonl"
    left = right = 0.0
    with open(events, "w") as fh:
        for i in range(1, 401):
            left, right = left + 1.0, right + (1.0 if i < 200 else 1.2)
            fh.write(json.dumps({"t": i / 40, "input": "wheels_mm", "value": {"left": left, "right": right}}) + "\n")
    log = record(tmp_path / "odo.log", os.path.join(ROOT, "specs/fsm_square.yaml"), None, None, str(events))
    out = tmp_path / "odo.png"
    r = scarab("plot", log, "-o", str(out))
    assert r.returncode == 0
    assert r.stderr == ("note: no ground truth: the log was not recorded in the simulator, so there are no "
                        "walls and no true path (odometry frame)\n")
    assert png_size(out)[0] == 1000 and not blank_band_under_the_map(out)
    fig, notes = figure(load_log(log))
    ax = fig.axes[0]
    assert set(lines(ax)) == {"odometry (position)", "start", "end"}
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (mm, odometry frame)", "y (mm, odometry frame)")
    assert ax.get_title() == "fsm-square without a simulator, 10.0 s"
    assert not [c for c in ax.collections if isinstance(c, PolyCollection)]
    odo = lines(ax)["odometry (position)"]
    assert (odo.get_xdata()[0], odo.get_ydata()[0]) == (0.0, 0.0) and odo.get_xdata()[199] == pytest.approx(199.0)
    # expect: the note is in the picture too
    assert any("no ground truth" in t.get_text() for t in fig.axes[1].texts)



def test_a_plan_without_odometry_gets_no_note_and_a_pose_under_another_name_does(tmp_path, spec_file):
    # expect: a controller that never uses odometry (the README's demo) is drawn without a word
    # about it; one whose pose signal has another name is told why its path is not drawn
    plain = spec_file("name: plain\noutputs:\n  motors: {left: 8, right: 8}\n", "plain.yaml")
    fig, notes = figure(load_log(record(tmp_path / "plain.log", plain, "worlds/dead_end.yaml", 2)))
    assert notes == [] and "odometry (position)" not in lines(fig.axes[0])
    posed = spec_file('name: posed\nsignals:\n  pose:\n    lift: "(float(infrared[0]), 0.0, 0.0)"\n'
                      "outputs:\n  motors: {left: 8, right: 8}\n", "posed.yaml")
    _, notes = figure(load_log(record(tmp_path / "posed.log", posed, "worlds/dead_end.yaml", 2)))
    assert notes == ["the plan's pose is 'pose', not 'position', so there is no odometry path"]

def test_the_graph_view_is_scarab_graphs_picture(tmp_path, spec_file):
    log = record(tmp_path / "ram.log", spec_file(RAM, "ram.yaml"), "worlds/dead_end.yaml", 1)
    fig, _ = figure(load_log(log), graph=True)
    images = [ax for ax in fig.axes if ax.images]
    assert len(fig.axes) == 3 and len(images) == 1
    assert images[0].get_title() == "the controller's graph (scarab graph)"
    h, w = images[0].images[0].get_array().shape[:2]
    assert w > h > 20  # a left-to-right graph of the odometry module and the motors


def test_bad_plots_say_what_is_wrong(tmp_path):
    clicks = tmp_path / "clicks.log"
    r = scarab("run", "specs/click_counter.yaml", "--inputs", "specs/click_counter.events.jsonl", "--record",
               str(clicks), "--quiet")
    assert r.returncode == 0, r.stderr
    r = scarab("plot", str(clicks), "-o", str(tmp_path / "x.png"))
    assert (r.returncode, r.stderr) == (1, f"error: {clicks}: nothing to draw: the log has no ground truth "
                                           "(record a run with --sim) and the plan has no 'position' signal\n")
    not_a_log = tmp_path / "a.txt"
    not_a_log.write_text("[1, 2]\n")
    r = scarab("plot", str(not_a_log))
    assert (r.returncode, r.stderr) == (1, f"error: {not_a_log}:1: not a Scarab log "
                                           f"(record one with 'scarab run ... --record {not_a_log}')\n")
    r = scarab("plot", str(clicks), "-o", str(tmp_path / "x.gif"))
    assert (r.returncode, r.stderr) == (2, f"error: cannot write a picture as '{tmp_path / 'x.gif'}': "
                                           "name it .png, .svg or .pdf\n")
    r = scarab("plot", str(clicks), "-o", str(tmp_path / "x.png"), "--size", "big")
    assert (r.returncode, r.stderr) == (2, "error: --size takes WIDTHxHEIGHT in pixels, 100 to 10000 each, "
                                           "not 'big'\n")
    code = ("import sys; sys.modules['matplotlib'] = None; sys.argv = ['scarab'] + sys.argv[1:]\n"
            "from scarab.cli.main import main; main()")
    r = subprocess.run([sys.executable, "-c", code, "plot", str(clicks), "-o", str(tmp_path / "x.png")],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stderr) == (2, "error: scarab plot needs matplotlib, which is not installed\n"
                                           "  hint: pip install 'scarab[plot]'\n")
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "clicks.log"]
