"""Every number of every request body replaced by hostile values: always a JSON 4xx (or a 2xx), never a 500 or traceback."""
import json
import re

import httpx
import pytest

from host.cloud.service.devserver import ServiceProcess
from host.cloud.shared.control_wire import config_to_dict
from host.control.config import load_controller_config
from host.robot import load_robot
from host.world.load import scenario_path

import tomllib

BAD = "__hostile__"
# Raw JSON text: Python's json reads NaN and Infinity, 1e400 as inf, 400-digit integers as ints.
HOSTILE = {
    "huge int": "1" + "0" * 400,
    "huge negative int": "-" + "9" * 400,
    "2^63": str(2**63),
    "NaN": "NaN",
    "Infinity": "Infinity",
    "-Infinity": "-Infinity",
    "1e400": "1e400",
    "-0": "-0",
    "-0.0": "-0.0",
    "string": '"12"',
    "null": "null",
    "true": "true",
    "list": "[1]",
    "object": '{"a": 1}',
    "deep nesting": "[" * 3000 + "]" * 3000,
    "deep objects": '{"a":' * 600 + "1" + "}" * 600,
}


def _bodies():
    robot, cfg = load_robot().to_dict(), config_to_dict(load_controller_config())
    rules = len(load_controller_config().fuzzy_centers)
    world = tomllib.loads(scenario_path("two_obstacles").read_text(encoding="utf-8"))
    planning = {"kind": "prm", "node_count": 50, "neighbours": 5, "robot_radius_m": 0.2, "margin_m": 0.05,
                "seed": 1, "boundary_fraction": 0.3}
    two = [[0.0, 0.1, 0.2], [0.0, 0.1, 0.2]]
    batch = {"first_seq": 0, "t": [0.0, 0.015], "v": two, "u": two, "s": [[1, 1, 1], [1, 1, 1]], "e": two,
             "h": [[[1.0] + [0.0] * (rules - 1)] * 3] * 2}
    return {
        ("PUT", "/v1/maps/{map_id}"): ("/v1/maps/sweep", {"world": world, "planning": planning}),
        ("POST", "/v1/maps/{map_id}/obstacles"): ("/v1/maps/target/obstacles", {
            "circles": [{"x_m": 2.0, "y_m": 1.0, "radius_m": 0.1}],
            "segments": [{"x1_m": 0.0, "y1_m": 1.5, "x2_m": 1.0, "y2_m": 1.5}]}),
        ("POST", "/v1/gains"): ("/v1/gains", {"robot": robot, "controller": cfg}),
        ("PUT", "/v1/adapt/{session}"): ("/v1/adapt/sweep", {"robot": robot, "controller": cfg, "forget_s": 60.0}),
        ("POST", "/v1/adapt/{session}"): ("/v1/adapt/sweep", batch),
    }


def _numeric_paths(value, path=()):
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _numeric_paths(item, (*path, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _numeric_paths(item, (*path, i))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path


def _with_hostile(body, path, raw):
    copy = json.loads(json.dumps(body))
    node = copy
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = BAD
    return json.dumps(copy).replace(f'"{BAD}"', raw)


@pytest.fixture(scope="module")
def service():
    with ServiceProcess("--map", "target=two_obstacles", "--refresh-s", "3600") as s:
        yield s


def test_the_sweep_covers_every_route_that_takes_a_body(service):
    schema = httpx.get(service.url + "/openapi.json").json()
    with_body = {(method.upper(), path) for path, item in schema["paths"].items()
                 for method, op in item.items() if isinstance(op, dict) and "requestBody" in op}
    assert with_body == set(_bodies())


@pytest.mark.parametrize("route", list(_bodies()), ids=lambda r: f"{r[0]} {r[1]}")
def test_hostile_numbers_get_a_json_4xx(service, route):
    url, body = _bodies()[route]
    method = route[0]
    failures = []
    log_start = service.log.seek(0, 2)
    with httpx.Client(base_url=service.url, timeout=30, headers={"content-type": "application/json"}) as client:
        if route[1].startswith("/v1/adapt/{session}") and method == "POST":
            assert client.put(url, content=json.dumps(_bodies()[("PUT", "/v1/adapt/{session}")][1])).status_code < 300
        paths = list(_numeric_paths(body))
        assert paths
        for path in paths:
            for name, raw in HOSTILE.items():
                where = f"{'.'.join(map(str, path))} = {name}"
                try:
                    response = client.request(method, url, content=_with_hostile(body, path, raw))
                except httpx.TransportError as exc:
                    failures.append(f"{where}: the connection failed: {exc}")
                    continue
                if response.status_code >= 500:
                    failures.append(f"{where}: {response.status_code} {response.text[:80]}")
                    continue
                if response.status_code >= 400:
                    detail = response.json().get("detail") if "json" in response.headers["content-type"] else None
                    if not isinstance(detail, str) or "\n" in detail or not detail:
                        failures.append(f"{where}: {response.status_code} without a one-line detail: {response.text[:80]}")
    service.log.seek(log_start)
    log = service.log.read().decode(errors="replace")
    assert not failures, f"{len(failures)} failures, first: {failures[:5]}"
    assert "Traceback" not in log and not re.search(r"Exception in ASGI", log), log[-2000:]


def test_an_integer_beyond_float_range_names_its_field(service):
    world = tomllib.loads(scenario_path("two_obstacles").read_text(encoding="utf-8"))
    text = _with_hostile({"world": world}, ("world", "circle", 1, "x_m"), HOSTILE["huge int"])
    response = httpx.put(service.url + "/v1/maps/overflow", content=text, headers={"content-type": "application/json"})
    assert response.status_code == 422 and response.headers["content-type"] == "application/json"
    assert "world.circle[1].x_m = 1000000000" in response.json()["detail"]
    assert "(401 characters) is beyond +-1e+09" in response.json()["detail"]
