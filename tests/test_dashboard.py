"""The dashboard's server and source without a browser: inputs, access, bounded buffers.

Runs are on the wall clock in a thread (tests/data/dashboard/helpers.py); checks on
time are about order and counts, never speed.
"""
from __future__ import annotations

import http.client
import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "data" / "dashboard"))
from dashclient import Probe, Run, WsClient  # noqa: E402

from scarab.dashboard import adapt  # noqa: E402
from scarab.dashboard.state import CHUNK, Client, View  # noqa: E402
from scarab.runtime.values import Just  # noqa: E402

ROOT = Path(__file__).parent.parent
SCARAB = [sys.executable, "-m", "scarab"]

KEYS_SPEC = """
name: host-inputs
inputs:
  keys.wasd: "{x: Int, y: Int}"
  keys.space: Bool
  keys.enter: Bool
  mouse.click: (Float, Float)
outputs:
  wasd: keys.wasd
  space: keys.space
  enter: keys.enter
  click: mouse.click
"""


def get(port: int, path: str, host: str = "127.0.0.1", headers=None) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection(host, port, timeout=5)
    conn.request("GET", path, headers=headers or {})
    resp = conn.getresponse()
    body = resp.read()
    conn.close()
    return resp.status, body


def test_keys_clicks_and_stop_from_a_page_are_input_events(spec_file):
    with Run(spec_file(KEYS_SPEC)) as run:
        page = WsClient(run.port)
        hello = page.wait(lambda m: m)[0]
        assert hello["type"] == "hello" and hello["inputs"] == ["keys.enter", "keys.space", "keys.wasd", "mouse.click"]
        page.send({"t": "key", "key": "w", "down": True})
        page.send({"t": "key", "key": "w", "down": True})  # a key already held: no event
        page.send({"t": "key", "key": "a", "down": True})
        page.send({"t": "key", "key": "space", "down": True})
        page.send({"t": "key", "key": "space", "down": False})
        page.send({"t": "key", "key": "enter", "down": True})
        page.send({"t": "click", "x": 120.5, "y": -40})
        page.send({"t": "click", "x": float("nan"), "y": 1})  # not a point: ignored
        page.send({"t": "key", "key": "q", "down": True})  # not a key the page feeds: ignored
        got = run.wait_outputs(lambda o: len(o) >= 6)
        # expect: w, then w+a, space down and up, enter, the click
        assert got == [("wasd", {"x": 0, "y": 1}), ("wasd", {"x": -1, "y": 1}), ("space", True), ("space", False),
                       ("enter", True), ("click", (120.5, -40.0))]
        other = WsClient(run.port)
        other.send({"t": "key", "key": "d", "down": True})  # held on another page: a and d cancel out
        assert run.wait_outputs(lambda o: len(o) >= 7)[6:] == [("wasd", {"x": 0, "y": 1})]
        page.close()  # a page that goes away lets go of its keys: only d is held now
        assert run.wait_outputs(lambda o: len(o) >= 9)[7:] == [("wasd", {"x": 1, "y": 0}), ("enter", False)]
        other.send({"t": "stop"})
        run.join()
        with pytest.raises(AssertionError):
            other.wait(lambda m: False, timeout=3)  # until the server closes it
    assert run.summary.reason == "stopped from the dashboard"
    assert (other.closed.code, other.closed.reason) == (1001, "run ended: stopped from the dashboard")


def test_a_page_that_goes_away_costs_no_more_frames(spec_file):
    with Run(spec_file(KEYS_SPEC)) as run:
        page = WsClient(run.port)
        page.wait(lambda m: len(m) >= 3)  # the greeting and two frames
        assert run.dashboard.next_due() is not None
        page.close()
        deadline = time.monotonic() + 5
        while run.dashboard._clients and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not run.dashboard._clients and run.dashboard.next_due() is None  # no page: no frames asked for


def test_the_run_ending_tells_the_page_why(spec_file):
    with Run(spec_file(KEYS_SPEC), duration=0.5) as run:
        page = WsClient(run.port)
        run.join()
        with pytest.raises(AssertionError):
            page.wait(lambda m: False, timeout=2)
    assert page.closed.code == 1001 and page.closed.reason == "run ended: duration"


def test_another_host_needs_the_token_in_every_request(spec_file):
    with Run(spec_file(KEYS_SPEC), host="127.0.0.2") as run:
        token = run.dashboard.token
        assert token and len(token) >= 20 and run.dashboard.url == f"http://127.0.0.2:{run.port}/{token}/"
        # expect: without the token, or with another one, nothing is served
        for path in ("/", "/app.js", "/ws", f"/{token[:-1]}x/", f"/x/{token}/"):
            status, body = get(run.port, path, "127.0.0.2")
            assert (status, body) == (403, b"this dashboard needs its token: open the address scarab run printed\n"), path
        assert WsClient(run.port, "/ws", "127.0.0.2").status == 403
        assert WsClient(run.port, f"/{token[:-1]}x/ws", "127.0.0.2").status == 403
        # expect: with it, the page, its scripts and the websocket
        status, body = get(run.port, f"/{token}/", "127.0.0.2")
        assert status == 200 and b'<script src="app.js"></script>' in body
        assert get(run.port, f"/{token}/app.js", "127.0.0.2")[0] == 200
        page = WsClient(run.port, f"/{token}/ws", "127.0.0.2")
        assert page.status == 101 and page.wait(lambda m: m)[0]["type"] == "hello"


def test_loopback_answers_only_loopback_names_and_its_own_pages(spec_file):
    with Run(spec_file(KEYS_SPEC)) as run:
        assert run.dashboard.token is None and run.dashboard.url == f"http://127.0.0.1:{run.port}/"
        assert get(run.port, "/")[0] == 200
        assert get(run.port, "/", headers={"Host": f"localhost:{run.port}"})[0] == 200
        # a page of another site that resolves its name to 127.0.0.1 (DNS rebinding)
        assert get(run.port, "/", headers={"Host": f"evil.example:{run.port}"}) == \
            (403, b"this dashboard answers only to a loopback address (127.0.0.1)\n")
        # a page of another site opening a websocket to us
        assert WsClient(run.port, headers=[("Origin", "http://evil.example")]).status == 403
        assert WsClient(run.port, headers=[("Origin", f"http://127.0.0.1:{run.port}")]).status == 101
        assert get(run.port, "/nothing")[0] == 404
        conn = http.client.HTTPConnection("127.0.0.1", run.port, timeout=5)
        conn.request("POST", "/", body=b"x")
        resp = conn.getresponse()
        assert (resp.status, resp.getheader("allow"), resp.read()) == (405, "GET, HEAD", b"method not allowed\n")
        conn.request("GET", "/app.js")  # the same connection, kept alive
        resp = conn.getresponse()
        assert resp.status == 200 and resp.getheader("content-type") == "text/javascript; charset=utf-8"
        assert resp.getheader("content-security-policy").startswith("default-src 'none'; script-src 'self'")
        resp.read()
        conn.close()


def test_bad_bytes_get_400_and_do_not_stop_the_run(spec_file):
    with Run(spec_file(KEYS_SPEC)) as run:
        with socket.create_connection(("127.0.0.1", run.port), timeout=5) as s:
            s.sendall(b"\x00\x01garbage\r\n\r\n")
            assert s.recv(100).startswith(b"HTTP/1.1 400 Bad Request\r\n")
        with socket.create_connection(("127.0.0.1", run.port), timeout=5) as s:
            s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX: " + b"a" * 20000)  # a head past 16 KiB
            assert s.recv(100).startswith(b"HTTP/1.1 400 Bad Request\r\n")
        page = WsClient(run.port)
        page.send({"t": "click", "x": 1, "y": 2})
        assert run.wait_outputs(lambda o: o) == [("click", (1.0, 2.0))]



def test_a_request_whose_body_comes_in_a_later_read_is_answered(spec_file):
    # under load a POST's head and body arrive in two reads: the request was forgotten between
    # them, and answering its end raised AttributeError in the engine's thread, ending the run
    with Run(spec_file(KEYS_SPEC)) as run:
        with socket.create_connection(("127.0.0.1", run.port), timeout=5) as s:
            s.sendall(b"POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 4\r\n\r\nab")
            time.sleep(0.3)  # the dashboard reads the head and half the body
            s.sendall(b"cd")
            assert s.recv(200).startswith(b"HTTP/1.1 405 Method Not Allowed\r\n")
        page = WsClient(run.port)  # and the run goes on
        page.send({"t": "click", "x": 1, "y": 2})
        assert run.wait_outputs(lambda o: o) == [("click", (1.0, 2.0))]

GROWING = """
name: growing-map
signals:
  t:
    every: 25ms
  position: "(t * 10.0, 0.0, 0.0)"
  current_obstacles: "map(\\\\i -> (t * 10.0, float(i)), range(0, 400))"
  obstacles:
    fold: current_obstacles
    init: "[]"
    step: obstacles ++ current_obstacles
outputs:
  seen: len(obstacles)
"""
FRAME_MAX = 14 * CHUNK + 1024  # a frame: at most CHUNK points of at most 14 bytes, and a few small fields


def test_a_page_that_stops_reading_holds_at_most_one_frame(spec_file):
    """A stalled tab: the server holds one frame for it, however long the run, and skips the rest."""
    held: list[int] = []  # bytes the server holds for the stalled page, every 0.1 s

    def look(now):
        if stalled_conn:
            held.append(len(stalled_conn[0].out))

    stalled_conn = []
    with Run(spec_file(GROWING), extra=[Probe(0.1, look)]) as run:
        stalled = WsClient(run.port, rcvbuf=4096)  # and then it never reads again
        deadline = time.monotonic() + 5
        while not run.dashboard.server.websockets and time.monotonic() < deadline:
            time.sleep(0.01)
        stalled_conn.append(run.dashboard.server.websockets[0])
        reader = WsClient(run.port)  # a page that reads, beside it
        reader.wait(lambda m: sum(len(x.get("obstacles", ())) for x in m) >= 2 * 40000, timeout=30)
        client = run.dashboard._clients[stalled_conn[0]]
        stalled.close()
    # expect: the stalled page fell behind and skipped frames while the other read 40,000
    # points; what the server held for it never passed one frame and did not grow
    assert client.skipped > 10 and client.sent < client.skipped
    assert 0 < max(held) <= FRAME_MAX
    half = len(held) // 2
    assert max(held[half:]) <= FRAME_MAX and len(held) > 10


def test_a_run_driven_from_the_page_is_recorded_and_replays(spec_file, tmp_path):
    log = tmp_path / "run.log"
    proc = subprocess.Popen([*SCARAB, "run", spec_file(KEYS_SPEC), "--dashboard", "--dashboard-port", "0",
                             "--record", str(log)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    port = int(proc.stderr.readline().rsplit(":", 1)[1].strip("/\n"))
    page = WsClient(port)
    for msg in ({"t": "key", "key": "s", "down": True}, {"t": "click", "x": 3, "y": 4},
                {"t": "key", "key": "s", "down": False}, {"t": "stop"}):
        page.send(msg)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0 and "run ended (stopped from the dashboard)" in err
    assert [json.loads(line)["value"] for line in out.splitlines()] == [{"x": 0, "y": -1}, [3.0, 4.0], {"x": 0, "y": 0}]
    replay = subprocess.run([*SCARAB, "replay", str(log), "--check", "--quiet"], capture_output=True, text=True, timeout=30)
    assert (replay.returncode, replay.stderr) == (0, "replay matches the recording: 3 outputs\n")


def test_a_wrong_host_input_type_stops_before_the_run(spec_file):
    path = spec_file("""
        name: wrong
        inputs:
          keys.space: Int
        outputs:
          n: keys.space
        """)
    proc = subprocess.run([*SCARAB, "run", path, "--dashboard", "--dashboard-port", "0", "--duration", "1"],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 1
    assert proc.stderr == (f"{path}:3:3: error: input 'keys.space' is declared as Int, but the dashboard sends Bool\n"
                           "  hint: declare it as keys.space: \"Bool\" (docs/dashboard.md)\n")


def test_a_port_in_use_is_an_error_with_a_hint(spec_file):
    path = spec_file(KEYS_SPEC)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        proc = subprocess.run([*SCARAB, "run", path, "--dashboard", "--dashboard-port", str(port), "--duration", "1"],
                              capture_output=True, text=True, timeout=30)
    assert proc.returncode == 1
    assert proc.stderr == (f"error: the dashboard cannot listen on 127.0.0.1:{port}: Address already in use\n"
                           "  hint: give another --dashboard-port, or 0 for a free one\n")


def test_dashboard_with_sim_runs_on_the_wall_clock(spec_file):
    path = spec_file("""
        name: wall
        signals:
          t:
            every: 100ms
        outputs:
          motors: "{left: 1, right: 1}"
        """)
    start = time.monotonic()
    proc = subprocess.run([*SCARAB, "run", path, "--sim", str(ROOT / "worlds/empty.yaml"), "--dashboard",
                           "--dashboard-port", "0", "--duration", "1", "--quiet"],
                          capture_output=True, text=True, timeout=30)
    took = time.monotonic() - start
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    assert lines[0].startswith("dashboard: http://127.0.0.1:") and lines[-1].startswith("run ended (duration) at t=1.000s")
    assert took >= 1.0  # a virtual clock would have run the second at once


# -- what the page is sent ------------------------------------------------------------------
class _Program:
    def __init__(self, **values):
        self.names = list(values)
        self.V = list(values.values())


def test_accumulated_obstacles_go_out_once_in_chunks_and_again_after_a_reset():
    pts = [(float(i), 1.0) for i in range(CHUNK + 10)]
    prog = _Program(obstacles=pts)
    view = View(prog)
    view.update(0.0)
    a, b = Client(), Client()

    def frame(t, client):
        return json.loads(view.frame(t, client))

    first = frame(0.0, a)
    assert first["obstacles_reset"] and first["obstacles"] == [c for p in pts[:CHUNK] for c in p]
    assert frame(0.1, a)["obstacles"] == [c for p in pts[CHUNK:] for c in p]  # the rest, at the next frame
    assert "obstacles" not in frame(0.2, a)  # nothing new
    prog.V[0] = pts + [(7.0, 7.0)]  # grew: only the new point
    view.update(0.3)
    assert frame(0.3, a)["obstacles"] == [7.0, 7.0]
    assert len(frame(0.3, b)["obstacles"]) == 2 * CHUNK  # a new page starts from the first point
    prog.V[0] = [(5.0, 5.0)]  # not a longer list: every page starts again
    view.update(0.4)
    again = frame(0.4, a)
    assert again["obstacles_reset"] and again["obstacles"] == [5.0, 5.0]


def test_fields_are_sent_when_they_change_and_to_a_page_that_missed_them():
    prog = _Program(position=(1.0, 2.0, 0.5), target=None, infrared=[0] * 8)
    view = View(prog)
    view.update(0.0)
    a = Client()
    # expect: no target (Nothing) is what the page starts with, so it is not sent
    assert view.frame(0.0, a) == ('{"type":"frame","t":0.000,"infrared":[0,0,0,0,0,0,0,0],"position":[1.0,2.0,0.5],'
                                  '"values":["(1.0, 2.0, 0.5)","Nothing","[0, 0, 0, 0, 0, 0, 0, 0]"]}')
    prog.V[1] = Just((10.0, -3.25))
    view.update(0.05)
    assert view.frame(0.05, a) == '{"type":"frame","t":0.050,"target":[10.0,-3.2]}'
    view.update(0.25)
    late = Client(versions={"infrared": 1, "position": 1})  # had the first frame only
    assert view.frame(0.25, late) == ('{"type":"frame","t":0.250,"target":[10.0,-3.2],'
                                      '"values":["(1.0, 2.0, 0.5)","Just (10.0, -3.25)","[0, 0, 0, 0, 0, 0, 0, 0]"]}')


def test_a_signal_of_another_shape_is_not_shown_and_said_once():
    warned = []
    prog = _Program(position=5)
    view = View(prog, warn=warned.append)
    view.update(0.0)
    view.update(0.1)
    assert view.frame(0.1, Client()) == '{"type":"frame","t":0.100,"values":["5"]}'
    assert warned == ["signal 'position' cannot be shown as position (TypeError: cannot unpack non-iterable int object)"]


def test_signals_are_found_at_the_root_under_the_robot_and_under_a_module():
    from scarab.dashboard.state import find
    names = ["odo.position", "r1.infrared", "infrared", "position"]
    assert find(names, "position", None) == 3
    assert find(names[:1], "position", None) == 0
    assert find(names, "infrared", "r1") == 1
    assert find(names, "light", None) is None


def test_the_adapter_reads_the_navigation_values():
    class Mesh:
        def to_json(self):
            return {"fineness": 30.0, "blocked": [[1, 2], [-1, 0]], "points": 9}

    assert adapt.mesh(Mesh()) == {"f": 30.0, "blocked": [1, 2, -1, 0]}
    assert adapt.path(Just((2.5, [(0, 0), (1, 1)])), 30.0) == [15.0, 15.0, 45.0, 45.0]
    assert adapt.path(None, 30.0) is None and adapt.path(Just((1.0, [(0, 0)])), None) is None
    assert adapt.flat([(1.04, float("nan")), (1.06, -2.0)]) == [1.1, -2.0]
    assert adapt.short(list(range(100)), 20) == "[0, 1, 2, 3, 4, 5, 6…"
    assert adapt.short({"left": 0.123456, "right": True}) == "{left: 0.1235, right: True}"
    assert adapt.short(Mesh()) == "<Mesh>"


def test_inputs_declared_with_a_dot_are_read_by_their_whole_name(run_spec):
    outputs, _ = run_spec("""
        name: dotted
        inputs:
          keys.wasd: "{x: Int, y: Int}"
        signals:
          last:
            fold: keys.wasd
            init: "{x: 0, y: 0}"
            step: keys.wasd
        outputs:
          motors: "{left: 3 * keys.wasd.y - 2 * last.x, right: 3 * keys.wasd.y + 2 * last.x}"
        """, [(0.5, "keys.wasd", {"x": 1, "y": 1})])
    assert outputs == [(0.5, "motors", {"left": 1, "right": 5})]


def test_a_misspelt_dotted_input_says_what_it_may_be(spec_file):
    from scarab.compiler import SpecError, compile_file
    path = spec_file("""
        name: dotted
        inputs:
          keys.wasd: "{x: Int, y: Int}"
        outputs:
          n: keys.wads.y
        """)
    with pytest.raises(SpecError) as err:
        compile_file(path)
    # keys is also the host's group of inputs (scarab/robots/host.py): the message names the input
    assert err.value.render() == (f"{path}:5:6: error: unknown host input 'keys.wads'\n"
                                  " 5 |   n: keys.wads.y\n"
                                  "   |      ^^^^^^^^^^^\n"
                                  "  hint: did you mean 'keys.wasd'?")


def test_the_adapter_reads_the_librarys_own_points_and_mesh():
    from scarab.lib import mesh as nav_mesh
    from scarab.lib.points import points_of

    pts = points_of([(100.0, 0.0), (101.0, 0.0), (102.0, 0.0), (103.0, 0.0)])
    mesh = nav_mesh.make(30.0, 35.0, 3).add(pts)
    shown = adapt.mesh(mesh)
    assert shown["f"] == 30.0 and shown["blocked"] == [c for cell in mesh.blocked_cells() for c in cell] != []
    prog = _Program(obstacles=pts)
    view = View(prog)
    view.update(0.0)
    page = Client()
    assert json.loads(view.frame(0.0, page))["obstacles"] == [100.0, 0.0, 101.0, 0.0, 102.0, 0.0, 103.0, 0.0]
    prog.V[0] = pts.add([(5.0, 6.0)])  # Points grow in place: the page gets the new point only
    view.update(0.1)
    assert json.loads(view.frame(0.1, page))["obstacles"] == [5.0, 6.0]
