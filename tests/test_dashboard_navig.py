"""The shipped keyboard and click controllers driven from the dashboard's page, in headless Chromium.

``with_manual`` on a fake robot: space hands the wanderer's wheels to the keys and back.
``navigator`` in the simulated maze: a click on the map sets its target, it plans and
drives there, and Enter clears the target.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent / "data" / "khepera"))
from fakerobot import FakeRobot  # noqa: E402
from test_dashboard_browser import browser, page, serve, until, wait_js  # noqa: E402,F401  (fixtures too)

SPECS = Path(__file__).parent.parent / "specs"


def driving(robot: FakeRobot, command: str) -> None:
    """Wait until the last wheel command the robot got is ``command`` (it is also asked for its IR)."""
    robot.wait_for(lambda c: [d for d in c if d.startswith("D,")][-1:] == [command])


def test_space_hands_the_wanderer_to_the_keys_and_back(tmp_path, page):
    with FakeRobot("tcp") as robot:
        proc, url = serve(tmp_path, (SPECS / "with_manual.yaml").read_text(), "--tcpip",
                          robot.url.removeprefix("socket://"), "--poll", "50")  # it reads the IR: ask for it
        try:
            page.goto(url)
            wait_js(page, "window.scarab.hello !== null")
            unused = "[...document.querySelectorAll('kbd.unused')].map(k => k.dataset.key)"
            assert page.evaluate(unused) == ["enter"]  # it reads wasd and space
            robot.wait_for(lambda c: "D,4,4" in c)           # the wanderer: nothing in front (IR 10)
            page.keyboard.down("w")
            page.wait_for_timeout(300)
            driving(robot, "D,4,4")                          # the keys do nothing yet
            page.keyboard.press("Space")                     # manual on: w is held
            driving(robot, "D,3,3")
            page.keyboard.down("a")                          # w and a: about the left wheel
            driving(robot, "D,0,6")
            page.keyboard.up("w")
            page.keyboard.up("a")
            driving(robot, "D,0,0")
            page.keyboard.press("Space")                     # manual off: the wanderer again
            driving(robot, "D,4,4")
        finally:
            proc.terminate()
            proc.wait(10)


def test_a_click_sends_the_navigator_there_and_enter_clears_the_target(tmp_path, page):
    proc, url = serve(tmp_path, (SPECS / "navigator.yaml").read_text(), "--sim", "worlds/maze.yaml",
                      "--speed", "4", "--duration", "120")
    try:
        page.goto(url)
        wait_js(page, "window.scarab.stats.frames > 3")
        goal = (150.0, -150.0)  # the next cell but one, round a corner (the maze's (225, 225) mm)
        x, y = page.evaluate(f"scarab.map.toPage({goal[0]}, {goal[1]})")
        box = page.locator("#map").bounding_box()
        assert box["x"] < x < box["x"] + box["width"] and box["y"] < y < box["y"] + box["height"]
        page.mouse.click(x, y)
        target = until(lambda: page.evaluate("scarab.map.state.target"), what="target on the map")
        assert math.dist(target, goal) < 30  # the view may move between reading it and the click
        until(lambda: page.evaluate("scarab.map.state.path"), what="a path on the map")

        def there():
            pose = page.evaluate("scarab.map.state.pose")
            return math.dist(pose[:2], target) < 20

        until(there, timeout=30, what="the robot at the target")
        page.keyboard.press("Enter")
        until(lambda: page.evaluate("scarab.map.state.target === null"), what="the target cleared")
        assert proc.poll() is None  # still running: exploring again
    finally:
        proc.terminate()
        proc.wait(10)
