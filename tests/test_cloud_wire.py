"""The roadmap message: round trip, size, and everything garbage the robot must refuse."""
import base64
import json

import numpy as np
import pytest

from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.roadmap import PlanningParams, build_roadmap
from host.cloud.shared.wire import WireError, decode_roadmap, encode_roadmap
from host.cloud.study.maps import random_world_dict
from host.world.load import world_from_dict

WORLD = random_world_dict(1)


@pytest.fixture(scope="module")
def roadmap():
    return build_roadmap(ObstacleSet.from_world(world_from_dict(WORLD)), PlanningParams(node_count=300))


@pytest.fixture(scope="module")
def body(roadmap):
    return json.loads(encode_roadmap(roadmap, "m1", 3, 7, WORLD))


def _encode(body):
    return json.dumps(body).encode()


def test_round_trip_and_size(roadmap):
    payload = encode_roadmap(roadmap, "m1", 3, 7, WORLD)
    message = decode_roadmap(payload, "m1")
    assert message.version == "3.7" and message.version_key == (3, 7)
    assert np.array_equal(message.roadmap.nodes, roadmap.nodes)
    assert np.array_equal(message.roadmap.edges, roadmap.edges)
    assert message.roadmap.clearance_m == roadmap.clearance_m
    # float32 nodes (8 B), uint16 edge pairs (4 B), base64 (4/3) and the world as JSON.
    arrays = 4 / 3 * (8 * len(roadmap.nodes) + 4 * len(roadmap.edges))
    assert arrays < len(payload) < arrays + len(json.dumps(WORLD)) + 600


def _mutated(body, **changes):
    copy = json.loads(json.dumps(body))
    copy.update(changes)
    return _encode(copy)


def _bad_nodes(body, value):
    nodes = np.frombuffer(base64.b64decode(body["nodes_f32le"]), "<f4").copy()
    nodes[5] = value
    return base64.b64encode(nodes.tobytes()).decode()


def _bad_edges(body, fn):
    edges = np.frombuffer(base64.b64decode(body["edges_le"]), "<u2").copy().reshape(-1, 2)
    fn(edges)
    return base64.b64encode(edges.tobytes()).decode()


@pytest.mark.parametrize("make, reason", [
    (lambda b: b"{not json", "bad_json"),
    (lambda b: b"\xff\xfe", "bad_json"),
    (lambda b: b'{"map_version": NaN}', "bad_json"),
    (lambda b: b"[1, 2, 3]", "bad_schema"),
    (lambda b: _mutated(b, format="other/2"), "bad_schema"),
    (lambda b: _mutated(b, map_id="other"), "wrong_map"),
    (lambda b: _mutated(b, map_version="3"), "bad_schema"),
    (lambda b: _mutated(b, generation=True), "bad_schema"),
    (lambda b: _mutated(b, map_version=0), "bad_schema"),
    (lambda b: _mutated(b, kind="rrt"), "bad_schema"),
    (lambda b: _mutated(b, node_count=b["node_count"] + 1), "bad_schema"),
    (lambda b: _mutated(b, node_count=10**9), "bad_schema"),
    (lambda b: _mutated(b, nodes_f32le="!!!not base64"), "bad_schema"),
    (lambda b: _mutated(b, nodes_f32le=_bad_nodes(b, np.nan)), "bad_values"),
    (lambda b: _mutated(b, nodes_f32le=_bad_nodes(b, np.inf)), "bad_values"),
    (lambda b: _mutated(b, nodes_f32le=_bad_nodes(b, 1e6)), "bad_values"),
    (lambda b: _mutated(b, edges_le=_bad_edges(b, lambda e: e.__setitem__((0, 1), 60000))), "bad_values"),
    (lambda b: _mutated(b, edges_le=_bad_edges(b, lambda e: e.__setitem__(0, [4, 4]))), "bad_values"),
    (lambda b: _mutated(b, clearance_m=0.1), "bad_schema"),
    (lambda b: _mutated(b, world={"name": "x"}), "bad_world"),
])
def test_garbage_is_refused_with_a_reason(body, make, reason):
    with pytest.raises(WireError) as info:
        decode_roadmap(make(body), "m1")
    assert info.value.reason == reason
