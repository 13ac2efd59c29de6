"""CloudClient against a real service on loopback (and against a fake one that answers garbage)."""
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import httpx
import numpy as np
import pytest

from host.cloud.robot.client import CloudClient
from host.cloud.service.devserver import ServiceProcess
from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.roadmap import PlanningParams, build_roadmap
from host.cloud.shared.wire import encode_roadmap
from host.cloud.study.maps import random_world_dict
from host.world.load import world_from_dict

START, GOAL = (0.0, 0.0), (4.0, 0.0)


def _until(predicate, timeout_s=15.0, step_s=0.02):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(step_s)
    return False


class LoopProbe:
    """A 15 ms "control loop" in its own thread timing every client call it makes."""

    def __init__(self, client):
        self.client, self.durations_s, self.stopping = client, [], False
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        warm = False
        while not self.stopping:
            for call in (self.client.latest_plan, lambda: self.client.query(START, GOAL), self.client.status):
                t0 = time.perf_counter()
                call()
                if warm:  # the first cycle pays one-off costs (first-use allocations)
                    self.durations_s.append(time.perf_counter() - t0)
            warm = True
            time.sleep(0.015)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stopping = True
        self.thread.join()


def test_round_trip_report_and_merge():
    with ServiceProcess("--map", "two_obstacles") as service:
        with CloudClient(service.url, "two_obstacles", poll_s=0.2) as client:
            assert client.status().state == "no_plan" or client.latest_plan() is None
            assert _until(lambda: client.status().state == "fresh")
            plan = client.wait_for_plan(START, GOAL, 5.0)
            assert plan.ok and plan.waypoints[0] == START and plan.waypoints[-1] == GOAL
            assert plan.roadmap_version == "1.1"
            # An obstacle on the path: pruned and replanned locally at once, merged by the service later.
            x, y = plan.waypoints[1]
            t0 = time.monotonic()
            client.report_obstacle(x, y, 0.2)
            assert _until(lambda: client.latest_plan() is not plan, 2.0)
            repaired = client.latest_plan()
            assert time.monotonic() - t0 < 0.5 and repaired.ok
            assert client.status().counters["edges_pruned"] > 0
            pts = np.array(repaired.waypoints)
            hit = ObstacleSet(np.array([[x, y, 0.2]]), np.zeros((0, 4)), (), None)
            assert hit.segments_clear(pts[:-1], pts[1:], 0.284 - 1e-6).all()
            assert _until(lambda: client.status().roadmap_version == "2.2")
            status = client.status()
            assert status.map_version == 2 and status.reports_pending == 0 and status.counters["reports_sent"] == 1
        info = httpx.get(f"{service.url}/v1/maps/two_obstacles").json()
        assert info["reported_obstacles"] == 1


def test_latency_injection_slows_the_service_not_the_loop():
    with ServiceProcess("--map", "two_obstacles", "--inject-latency-ms", "200") as service:
        t0 = time.monotonic()
        assert httpx.get(service.url + "/v1/health").elapsed.total_seconds() >= 0.19
        with CloudClient(service.url, "two_obstacles", poll_s=0.2) as client, LoopProbe(client) as probe:
            assert _until(lambda: client.status().state == "fresh")
            assert time.monotonic() - t0 >= 0.2
            assert _until(lambda: client.latest_plan() is not None and client.latest_plan().ok, 5.0)
            time.sleep(1.0)
        calls = np.array(probe.durations_s)
        assert len(calls) > 100
        # Waiting on the service would take >= the injected 200 ms; tools/bench_cloud.py reports real maxima
        # (well under 1 ms); the bound here leaves room for a loaded CI machine's scheduling hiccups.
        assert np.percentile(calls, 99) < 1e-3 and calls.max() < 0.05


def test_outage_goes_stale_keeps_the_plan_and_recovers(tmp_path):
    service = ServiceProcess("--map", "two_obstacles", "--state-dir", str(tmp_path)).start()
    client = CloudClient(service.url, "two_obstacles", poll_s=0.2, stale_after_s=1.0, backoff_max_s=1.0).start()
    try:
        with LoopProbe(client) as probe:
            assert _until(lambda: client.status().state == "fresh")
            assert _until(lambda: client.latest_plan() is not None)
            before = client.latest_plan()
            service.kill()
            assert _until(lambda: client.status().state == "stale", 5.0)
            down = client.status()
            assert not down.connected and down.counters["network"] > 0 and down.backoff_s > 0
            assert client.latest_plan() is before and before.ok  # the last plan keeps answering
            time.sleep(1.0)
            service = ServiceProcess("--map", "two_obstacles", "--state-dir", str(tmp_path), port=service.port).start()
            assert _until(lambda: client.status().state == "fresh", 15.0)
            assert _until(lambda: client.status().roadmap_version == "1.2", 15.0)  # same map, next generation
        assert client.status().counters["refused"] == 0
        calls = np.array(probe.durations_s)
        assert np.percentile(calls, 99) < 1e-3 and calls.max() < 0.05  # a blocked call would wait >= 2 s
    finally:
        client.stop()
        service.kill()


class FakeService:
    """A tiny HTTP server answering GET /v1/maps/m/roadmap with whatever the test queues."""

    def __init__(self):
        self.answers: list[tuple[int, bytes]] = []
        self.served = 0
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self):
                status, body = fake.answers[min(fake.served, len(fake.answers) - 1)]
                fake.served += 1
                self.send_response(status)
                self.send_header("content-type", "application/json")
                self.send_header("content-length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *args):
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self):
        self.server.shutdown()
        self.server.server_close()


def _valid_payload(map_version, generation, map_id="m"):
    world = random_world_dict(3)
    roadmap = build_roadmap(ObstacleSet.from_world(world_from_dict(world)), PlanningParams(node_count=200))
    return encode_roadmap(roadmap, map_id, map_version, generation, world)


@pytest.fixture
def fake():
    service = FakeService()
    yield service
    service.close()


def test_garbage_from_the_service_is_refused_and_counted(fake):
    good = json.loads(_valid_payload(1, 1))
    nan_nodes = dict(good, node_count=good["node_count"], nodes_f32le="AADAfw==" * 1)  # one NaN, wrong size too
    fake.answers = [(200, b"<html>oops</html>"), (200, b'{"format": "kiwi-roadmap/1"}'),
                    (200, json.dumps(nan_nodes).encode()), (200, _valid_payload(1, 1, map_id="other")),
                    (500, b"{}"), (200, b"")]
    with CloudClient(fake.url, "m", poll_s=0.05, backoff_min_s=0.05, backoff_max_s=0.05,
                     use_websocket=False) as client:
        assert _until(lambda: fake.served >= 8)
        status = client.status()
    assert status.state == "no_plan" and client.latest_plan() is None
    counters = status.counters
    assert counters["refused"] >= 5 and counters["roadmaps_accepted"] == 0
    assert counters["refused_bad_json"] >= 2 and counters["refused_bad_schema"] >= 2
    assert counters["refused_wrong_map"] == 1 and counters["http_error"] == 1


def test_an_older_map_version_is_refused(fake):
    fake.answers = [(200, _valid_payload(3, 2)), (200, _valid_payload(2, 9))]
    with CloudClient(fake.url, "m", poll_s=0.05, use_websocket=False) as client:
        assert _until(lambda: fake.served >= 4)
        status = client.status()
    assert status.roadmap_version == "3.2"
    assert status.counters["roadmaps_accepted"] == 1 and status.counters["refused_wrong_version"] >= 2


def test_a_wrong_token_is_counted_and_never_yields_a_plan():
    with ServiceProcess("--map", "two_obstacles", token="right-token-0123456789") as service:
        with CloudClient(service.url, "two_obstacles", token="wrong-token-0123456789", poll_s=0.1,
                         backoff_max_s=0.2) as client:
            assert _until(lambda: client.status().counters["unauthorised"] >= 2)
            assert client.status().state == "no_plan"
        with CloudClient(service.url, "two_obstacles", token="right-token-0123456789", poll_s=0.1) as client:
            assert _until(lambda: client.status().state == "fresh")
