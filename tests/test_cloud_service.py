"""The service on loopback, started as `kiwi cloud serve` in a subprocess: API, limits, auth, slow clients."""
import json
import os
import socket
import subprocess
import sys
import time

import httpx
import pytest
from websockets.exceptions import ConnectionClosedError
from websockets.sync.client import connect

from host.cloud.service.devserver import ROOT, ServiceProcess
from host.cloud.shared.wire import decode_roadmap
from host.cloud.study.maps import random_world_dict

TOKEN = "t0ken-for-the-tests-0123456789"


@pytest.fixture(scope="module")
def service():
    with ServiceProcess("--map", "two_obstacles", "--head-timeout-s", "1.5", "--request-timeout-s", "2") as s:
        s.wait_roadmap("two_obstacles")
        yield s


@pytest.fixture(scope="module")
def secured():
    with ServiceProcess("--map", "room", token=TOKEN) as s:
        yield s


def _put(service, map_id, world, **planning):
    return httpx.put(f"{service.url}/v1/maps/{map_id}", json={"world": world, "planning": planning},
                     headers=service.headers(), timeout=10)


def test_openapi_schema_lists_the_routes(service):
    schema = httpx.get(service.url + "/openapi.json").json()
    assert {"/v1/health", "/v1/maps", "/v1/maps/{map_id}", "/v1/maps/{map_id}/roadmap",
            "/v1/maps/{map_id}/obstacles"} <= set(schema["paths"])
    assert "HTTPBearer" in schema["components"]["securitySchemes"]


def test_upload_precompute_and_serve_a_roadmap(service):
    world = random_world_dict(11)
    answer = _put(service, "r11", world, kind="prm_star", node_count=800)
    assert answer.status_code == 201 and answer.json()["map_version"] == 1
    info = service.wait_roadmap("r11")
    assert info["roadmap"]["node_count"] == 800 and info["planning"]["kind"] == "prm_star"
    response = httpx.get(f"{service.url}/v1/maps/r11/roadmap")
    message = decode_roadmap(response.content, "r11")
    assert message.roadmap.kind == "prm_star" and len(message.roadmap.nodes) == 800
    assert response.headers["etag"] == f'"{message.version}"'
    assert response.headers["content-encoding"] == "gzip"  # httpx asks for it and undoes it
    unchanged = httpx.get(f"{service.url}/v1/maps/r11/roadmap", headers={"if-none-match": response.headers["etag"]})
    assert unchanged.status_code == 304 and unchanged.content == b""
    again = _put(service, "r11", world, node_count=300)
    assert again.status_code == 200 and again.json()["map_version"] == 2
    assert service.wait_roadmap("r11", 2)["roadmap"]["generation"] > message.generation


def test_reported_obstacles_join_the_map_and_the_next_roadmap(service):
    _put(service, "merge", random_world_dict(12), node_count=300)
    service.wait_roadmap("merge")
    report = {"circles": [{"x_m": 5.0, "y_m": 5.0, "radius_m": 0.3}], "segments": []}
    ack = httpx.post(f"{service.url}/v1/maps/merge/obstacles", json=report).json()
    assert ack == {"map_id": "merge", "map_version": 2, "added": 1, "skipped": 0}
    repeat = httpx.post(f"{service.url}/v1/maps/merge/obstacles", json=report).json()
    assert repeat["added"] == 0 and repeat["skipped"] == 1 and repeat["map_version"] == 2
    over_start = {"circles": [{"x_m": 0.6, "y_m": 0.6, "radius_m": 0.2}]}  # would make the map invalid
    assert httpx.post(f"{service.url}/v1/maps/merge/obstacles", json=over_start).json()["skipped"] == 1
    info = service.wait_roadmap("merge", 2)
    assert info["reported_obstacles"] == 1 and {"x_m": 5.0, "y_m": 5.0, "radius_m": 0.3} in info["world"]["circle"]
    message = decode_roadmap(httpx.get(f"{service.url}/v1/maps/merge/roadmap").content, "merge")
    assert message.map_version == 2


def test_websocket_announces_new_roadmaps(service):
    _put(service, "ws", random_world_dict(13), node_count=200)
    first = service.wait_roadmap("ws")["roadmap"]
    with connect(f"ws://127.0.0.1:{service.port}/v1/maps/ws/updates", open_timeout=5) as ws:
        current = json.loads(ws.recv(timeout=5))
        assert current["version"] == first["version"]
        httpx.post(f"{service.url}/v1/maps/ws/obstacles", json={"circles": [{"x_m": 3, "y_m": 3, "radius_m": 0.2}]})
        notice = json.loads(ws.recv(timeout=10))
        assert notice["event"] == "roadmap" and notice["map_version"] == 2 and notice["bytes"] > 0


@pytest.mark.parametrize("body, status, words", [
    ({"world": {"name": "x"}}, 422, "description is missing"),
    ({"world": {**random_world_dict(1), "polygon": [{"points": [[0, 0], [4, 0], [0, 3], [3, 4]]}]}}, 422, "simple"),
    ({"world": {k: v for k, v in random_world_dict(1).items() if k != "bounds"}}, 422, "bounds are required"),
    ({"world": {**random_world_dict(1), "circle": [{"x_m": 1e9, "y_m": 0, "radius_m": 1}]}}, 422, "within"),
    ({"world": random_world_dict(1), "planning": {"node_count": 100000}}, 422, "planning.node_count"),
    ({"world": random_world_dict(1), "planning": {"robot_radius_m": 5.0}}, 422, "planning.robot_radius_m"),
    ({"world": random_world_dict(1), "planning": {"margin_m": float("nan")}}, 422, "planning.margin_m"),
    ({"world": random_world_dict(1), "planning": {"kind": "rrt"}}, 422, "planning.kind"),
    ({"world": random_world_dict(1), "extra": 1}, 422, "extra"),
    ({"world": {**random_world_dict(1), "circle": [{"x_m": 1, "y_m": 1, "radius_m": 0.1}] * 2001}}, 422,
     "at most 2000"),
])
def test_bad_uploads_get_a_one_line_4xx(service, body, status, words):
    response = httpx.put(f"{service.url}/v1/maps/bad", content=json.dumps(body).encode(),
                         headers={"content-type": "application/json"}, timeout=10)
    assert response.status_code == status
    detail = response.json()["detail"]
    assert isinstance(detail, str) and "\n" not in detail and words in detail


def test_oversized_unknown_and_malformed_requests(service):
    big = b'{"world": {"name": "' + b"x" * (2 * 1024 * 1024) + b'"}}'
    response = httpx.put(f"{service.url}/v1/maps/big", content=big, headers={"content-type": "application/json"})
    assert response.status_code == 413 and "larger than" in response.json()["detail"]
    assert httpx.get(f"{service.url}/v1/maps/nope/roadmap").status_code == 404
    assert httpx.get(f"{service.url}/v1/maps/bad%20id!/roadmap").status_code == 422
    response = httpx.put(f"{service.url}/v1/maps/m", content=b"{nope", headers={"content-type": "application/json"})
    assert response.status_code == 422 and isinstance(response.json()["detail"], str)
    too_many = {"circles": [{"x_m": 1, "y_m": 1, "radius_m": 0.1}] * 101}
    assert httpx.post(f"{service.url}/v1/maps/two_obstacles/obstacles", json=too_many).status_code == 422
    nan = b'{"circles": [{"x_m": NaN, "y_m": 1, "radius_m": 0.1}]}'
    assert httpx.post(f"{service.url}/v1/maps/two_obstacles/obstacles", content=nan,
                      headers={"content-type": "application/json"}).status_code == 422


def test_slow_clients_cannot_stall_the_others(service):
    # Slowloris: connections that trickle a request head; and one that trickles a body.
    trickles = [socket.create_connection(("127.0.0.1", service.port)) for _ in range(20)]
    for s in trickles:
        s.sendall(b"GET /v1/health HTTP/1.1\r\nHost: x\r\n")
    slow_body = socket.create_connection(("127.0.0.1", service.port))
    slow_body.sendall(b"PUT /v1/maps/slow HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                      b"Content-Length: 1000\r\n\r\n{")
    t0 = time.monotonic()
    for _ in range(10):
        assert httpx.get(f"{service.url}/v1/health", timeout=2).status_code == 200
    assert time.monotonic() - t0 < 2.0
    time.sleep(2.5)  # past the 1.5 s head deadline and the 2 s request timeout
    for s in trickles:  # closed by the service: at the deadline, or at once past the 16 a client address may hold
        s.settimeout(2)
        try:
            assert s.recv(100) == b""
        except ConnectionResetError:
            pass
    slow_body.settimeout(2)
    assert b" 503 " in slow_body.recv(1000)


def test_every_request_needs_the_token_when_one_is_set(secured):
    url = secured.url
    for path in ("/v1/health", "/v1/maps", "/v1/maps/room/roadmap", "/openapi.json", "/docs"):
        for headers in ({}, {"authorization": "Bearer wrong"}, {"authorization": TOKEN}):
            response = httpx.get(url + path, headers=headers)
            assert response.status_code == 401, (path, headers)
            assert "bearer token" in response.json()["detail"]
    assert httpx.get(url + "/v1/maps", headers=secured.headers()).status_code == 200


@pytest.mark.parametrize("headers", [{}, {"authorization": "Bearer wrong"}])
def test_a_websocket_without_the_token_is_closed_with_1008(secured, headers):
    # Accepted, then closed with 1008 (policy violation): a browser's WebSocket sees the close code,
    # never a refused handshake's HTTP status.
    with connect(f"ws://127.0.0.1:{secured.port}/v1/maps/room/updates", open_timeout=5,
                 additional_headers=headers) as ws:
        with pytest.raises(ConnectionClosedError) as closed:
            ws.recv(timeout=5)
    assert closed.value.rcvd.code == 1008 and "bearer token" in closed.value.rcvd.reason
    with connect(f"ws://127.0.0.1:{secured.port}/v1/maps/room/updates", open_timeout=5,
                 additional_headers=secured.headers()) as ws:
        assert json.loads(ws.recv(timeout=20))["event"] == "roadmap"


def test_a_websocket_for_an_unknown_map_is_closed_with_1008(service):
    with connect(f"ws://127.0.0.1:{service.port}/v1/maps/nope/updates", open_timeout=5) as ws:
        with pytest.raises(ConnectionClosedError) as closed:
            ws.recv(timeout=5)
    assert closed.value.rcvd.code == 1008 and "no map 'nope'" in closed.value.rcvd.reason


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "host.cli", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize("host", ["0.0.0.0", "::", "10.1.2.3", "::ffff:127.0.0.1", "example.invalid"])
def test_refuses_to_listen_beyond_loopback_without_a_token(host):
    result = _cli("cloud", "serve", "--host", host, "--port", "0")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"kiwi cloud: refusing to listen on {host} without a token")


def test_every_loopback_address_may_serve_without_a_token_and_the_help_says_so():
    help_text = " ".join(_cli("cloud", "serve", "--help").stdout.split())
    assert "a loopback address (127.0.0.0/8, ::1, localhost) may go without a token; any other needs one" in help_text
    with ServiceProcess(host="127.0.0.2") as s:
        assert httpx.get(f"http://127.0.0.2:{s.port}/v1/health", timeout=5).status_code == 200


@pytest.mark.parametrize("token, reason", [
    (" " * 16, "only letters, digits and -._~+/"),
    ("\t" * 20, "only letters, digits and -._~+/"),
    ("a token with spaces in it", "only letters, digits and -._~+/"),
    ("short-7x", "at least 16 characters"),
    ("a" * 32, "at least 6 different characters"),
    ("abcdeabcdeabcdeabcde", "at least 6 different characters"),
    ("0123456789abcdefgh", "runs"),
    ("aaaaaaaabbbbbbbbcdefghij", "runs"),
])
def test_weak_tokens_are_refused_in_one_line(token, reason):
    for args, env in ((["--token", token], {}), ([], {"KIWI_CLOUD_TOKEN": token})):
        result = subprocess.run([sys.executable, "-m", "host.cli", "cloud", "serve", "--port", "0", *args], cwd=ROOT,
                                capture_output=True, text=True, timeout=60, env={**os.environ, **env})
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2 and len(lines) == 1 and reason in lines[0], (token, env, result.stderr)


def test_cli_rejects_bad_values_in_one_line():
    for args in (["--port", "70000"], ["--token", "short"], ["--map", "no_such_scenario"],
                 ["--inject-latency-ms", "-5"]):
        result = _cli("cloud", "serve", *args)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, (args, result.stderr)
