"""`kiwi ui`'s server without a browser: its token, other sites' pages, a silent page, pause, the command line."""
from __future__ import annotations

import json
import math
import time

import httpx
import pytest
import websockets.sync.client as ws_client
from websockets.exceptions import InvalidStatus, ConnectionClosed

from host.cli import main
from host.ui.runner import HEARTBEAT_TIMEOUT_S
from ui_fixtures import serve

TOKEN = "a-token-of-twenty-chars"
LINE = {"type": "stroke", "points_px": [[100 + 4 * i, 200] for i in range(101)], "scale_m_per_px": 0.01}  # 4 m


@pytest.fixture
def served():
    made = []

    def start(**kwargs):
        server, host, hub = serve(**kwargs)
        made.append((server, host))
        return server, host, hub
    yield start
    for server, host in made:
        host.stop("test over")
        host.wait(10)
        server.stop()


def _until(ws, kind, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = json.loads(ws.recv(timeout=timeout_s))
        if m["type"] == kind:
            return m
    raise AssertionError(f"no {kind} message")


def test_with_a_token_nothing_is_served_without_it(served):
    server, _host, _hub = served(token=TOKEN)
    assert httpx.get(server.url).status_code == 401
    assert httpx.get(server.url + "static/main.js").status_code == 401
    assert httpx.get(server.url + "?token=wrong-token-wrong-token").status_code == 401
    with httpx.Client() as client:
        first = client.get(server.url + f"?token={TOKEN}")
        assert first.status_code == 200 and "HttpOnly" in first.headers["set-cookie"]
        assert client.get(server.url + "static/main.js").status_code == 200  # the cookie carries it
    assert httpx.get(server.url + "api/world", headers={"authorization": f"Bearer {TOKEN}"}).status_code == 200
    with pytest.raises((InvalidStatus, ConnectionClosed)):
        with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
            ws.recv(timeout=2)
    with ws_client.connect(server.url.replace("http", "ws") + f"ws?token={TOKEN}") as ws:
        assert json.loads(ws.recv(timeout=5))["type"] == "hello"


def test_another_sites_page_cannot_open_the_socket(served):
    server, _host, _hub = served()
    with pytest.raises((InvalidStatus, ConnectionClosed)):
        with ws_client.connect(server.url.replace("http", "ws") + "ws", origin="http://evil.example") as ws:
            ws.recv(timeout=2)


def test_every_asset_is_served_locally(served):
    server, _host, _hub = served()
    page = httpx.get(server.url).text
    assert "http://" not in page and "https://" not in page
    for asset in ("static/main.js", "static/plan.js", "static/hand.js", "static/style.css"):
        response = httpx.get(server.url + asset)
        assert response.status_code == 200
        assert "https://" not in response.text and "http://" not in response.text


def test_a_page_that_goes_silent_stops_the_run(served):
    server, host, _hub = served()
    with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
        assert json.loads(ws.recv(timeout=5))["role"] == "driver"
        ws.send(json.dumps(LINE))
        assert _until(ws, "checked")["length_m"] == pytest.approx(4.0, abs=0.01)
        ws.send(json.dumps({"type": "go", "speed_m_s": 0.5}))
        _until(ws, "frame")
        silent = time.monotonic()  # no heartbeat from here on; the socket stays open
        assert host.wait(10)
        neutral = host.motor_record.neutral_since(silent)
    assert host.summary["stopped_by"] == f"the driving page went silent (no heartbeat for {HEARTBEAT_TIMEOUT_S:g} s)"
    assert neutral is not None and neutral - silent <= HEARTBEAT_TIMEOUT_S + 0.25


def test_pause_holds_the_robot_and_resume_finishes_the_track(served):
    server, host, _hub = served()
    with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
        json.loads(ws.recv(timeout=5))
        ws.send(json.dumps(LINE))
        _until(ws, "checked")
        ws.send(json.dumps({"type": "go", "speed_m_s": 0.5}))
        beat = lambda: ws.send('{"type": "heartbeat"}')  # noqa: E731
        while (host.frame or {}).get("t_s", 0.0) < 1.0:
            beat()
            time.sleep(0.05)
        ws.send('{"type": "pause"}')
        trace = []
        for _ in range(80):  # 4 s paused: it brakes, settles on the held reference point, stays
            beat()
            time.sleep(0.05)
            trace.append((host.frame["truth"], host.frame["reference"]))
        assert host.state == "paused"
        settled = [truth for truth, _ref in trace[-20:]]  # the last second
        assert max(math.dist(settled[0][:2], p[:2]) for p in settled) < 0.01
        assert math.dist(settled[-1][:2], trace[-1][1]) < 0.05  # where the reference holds
        assert all(ref == trace[-1][1] for _truth, ref in trace[-20:])
        ws.send('{"type": "resume"}')
        while host.state != "idle":
            beat()
            time.sleep(0.05)
    assert host.summary["stopped_by"] == "done" and host.summary["collisions"] == 0
    assert host.summary["final_error_cm"] < 10
    kinds = [e["kind"] for e in host.events]
    assert kinds.index("pause") < kinds.index("resume")


def test_the_command_refuses_an_open_address_without_a_token(capsys):
    assert main(["ui", "--host", "0.0.0.0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kiwi ui: refusing to listen on 0.0.0.0 without a token") and err.count("\n") == 1
    assert main(["ui", "--host", "0.0.0.0", "--token", "short"]) == 2
    assert "at least 16 characters" in capsys.readouterr().err
    assert main(["ui", "--port", "emu://no_such_world"]) == 2
    assert capsys.readouterr().err.startswith("kiwi ui: --port emu://no_such_world:")
    import socket

    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]
        assert main(["ui", "--http-port", str(port)]) == 2
    assert capsys.readouterr().err.startswith(f"kiwi ui: cannot listen on 127.0.0.1:{port}")


def test_driving_by_hand_obeys_the_limits_and_the_deadman(served):
    server, host, _hub = served()
    with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
        json.loads(ws.recv(timeout=5))
        ws.send('{"type": "drive", "vx_m_s": 0.2, "vy_m_s": 0, "wz_rad_s": 0}')
        assert "not driving by hand" in _until(ws, "error")["message"]
        ws.send('{"type": "hand"}')
        while host.frame is None:  # the link opens; the page beats meanwhile
            ws.send('{"type": "heartbeat"}')
            time.sleep(0.05)
        ws.send('{"type": "drive", "vx_m_s": 3.0, "vy_m_s": 0, "wz_rad_s": 0}')
        ws.send('{"type": "heartbeat"}')
        assert "beyond the robot's limit" in _until(ws, "error")["message"]
        for _ in range(20):  # 1 s of a held key
            ws.send('{"type": "heartbeat"}')
            ws.send('{"type": "drive", "vx_m_s": 0.2, "vy_m_s": 0, "wz_rad_s": 0}')
            time.sleep(0.05)
        released = host.frame["truth"]
        assert released[0] > 0.1  # it drove forwards
        commanded, measured = host.frame["wheel_speeds_m_s"], host.frame["measured_wheel_speeds_m_s"]
        assert max(abs(a - b) for a, b in zip(commanded, measured)) < 0.05  # the encoders agree
        for _ in range(30):  # the key let go: heartbeats only
            ws.send('{"type": "heartbeat"}')
            time.sleep(0.05)
        settled = host.frame["truth"]
        time.sleep(0.5)
        ws.send('{"type": "heartbeat"}')
        assert math.dist(host.frame["truth"][:2], settled[:2]) < 0.005  # at rest: the deadman took the twist away
        assert settled[0] - released[0] < 0.15
        ws.send('{"type": "stop"}')
        assert host.wait(5)
    assert host.summary["kind"] == "hand" and host.summary["collisions"] == 0


def test_the_sweep_merges_its_echoes_into_a_scan_of_the_first_obstacle(served):
    server, host, _hub = served()
    with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
        json.loads(ws.recv(timeout=5))
        ws.send('{"type": "sweep"}')
        while host.state != "idle" or host.summary is None:
            ws.send('{"type": "heartbeat"}')
            time.sleep(0.05)
    assert host.summary["kind"] == "sweep" and host.summary["stopped_by"] == "done"
    points = host.scan.points
    assert points
    # The obstacle at (1.5, 0), radius 0.15: its near face, within the sonar model's error.
    near = [p for p in points if abs(math.dist(p, (1.5, 0.0)) - 0.15) < 0.06]
    assert near, points


def test_after_a_run_its_log_and_plot_download(served, monkeypatch):
    # Of the downloads, not of the heartbeat (test_a_page_that_goes_silent_stops_the_run is): the
    # unpaced run holds the interpreter most of the time, and on a loaded machine this test's own
    # beats once came 0.3 s apart and stopped the run (CI, 3.16 s in). A wider allowance here.
    monkeypatch.setattr("host.ui.runner.HEARTBEAT_TIMEOUT_S", 3.0)
    server, host, _hub = served(pace=False)
    assert httpx.get(server.url + "api/run/log.jsonl").status_code == 404
    with ws_client.connect(server.url.replace("http", "ws") + "ws") as ws:
        json.loads(ws.recv(timeout=5))
        ws.send(json.dumps(LINE))
        _until(ws, "checked")
        ws.send(json.dumps({"type": "go", "speed_m_s": 0.5}))
        while host.state != "idle" or host.summary is None:
            ws.send('{"type": "heartbeat"}')
            time.sleep(0.02)
    assert host.summary["stopped_by"] == "done", host.summary
    log = httpx.get(server.url + "api/run/log.jsonl")
    rows = [json.loads(line) for line in log.text.splitlines()]
    assert log.status_code == 200 and len(rows) == host.summary["samples"] and "true_x_m" in rows[0]
    plot = httpx.get(server.url + "api/run/plot.png", timeout=30)
    assert plot.status_code == 200 and plot.content.startswith(b"\x89PNG")
