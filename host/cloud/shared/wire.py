"""The roadmap's wire format (JSON, arrays as base64 little-endian) and the robot side's strict decoder."""
from __future__ import annotations

import base64
import binascii
import json
import math
from dataclasses import dataclass

import numpy as np

from host.cloud.shared.roadmap import KINDS, Roadmap
from host.world.load import World, WorldError, world_from_dict

FORMAT = "kiwi-roadmap/1"
# What a robot accepts at most; the service's own caps are lower (host/cloud/service/limits.py).
MAX_NODES = 20_000
MAX_EDGES = 1_000_000
MAX_PAYLOAD_BYTES = 16 * 1024 * 1024


class WireError(ValueError):
    """A roadmap message that must not be used; `reason` is a short counter name."""

    def __init__(self, reason: str, message: str):
        super().__init__(f"{reason}: {message}")
        self.reason = reason


@dataclass(frozen=True)
class RoadmapMessage:
    """A decoded, validated roadmap as the service sent it, with the world it was built for."""

    map_id: str
    map_version: int
    generation: int
    roadmap: Roadmap
    world: World
    world_dict: dict
    payload_bytes: int

    @property
    def version(self) -> str:
        return f"{self.map_version}.{self.generation}"

    @property
    def version_key(self) -> tuple[int, int]:
        return (self.map_version, self.generation)


def encode_roadmap(roadmap: Roadmap, map_id: str, map_version: int, generation: int, world_dict: dict) -> bytes:
    """The message body: nodes float32 (8 B a node), edges uint16 pairs (uint32 past 65,535 nodes)."""
    index_dtype = "<u2" if len(roadmap.nodes) <= 0xFFFF else "<u4"
    body = {
        "format": FORMAT,
        "map_id": map_id,
        "map_version": map_version,
        "generation": generation,
        "version": f"{map_version}.{generation}",
        "kind": roadmap.kind,
        "robot_radius_m": roadmap.robot_radius_m,
        "clearance_m": roadmap.clearance_m,
        "edges_checked": roadmap.edges_checked,
        "node_count": int(len(roadmap.nodes)),
        "edge_count": int(len(roadmap.edges)),
        "edge_index_bytes": 2 if index_dtype == "<u2" else 4,
        "nodes_f32le": base64.b64encode(roadmap.nodes.astype("<f4").tobytes()).decode("ascii"),
        "edges_le": base64.b64encode(roadmap.edges.astype(index_dtype).tobytes()).decode("ascii"),
        "build_s": round(roadmap.build_s, 6),
        "world": world_dict,
    }
    return json.dumps(body, separators=(",", ":"), allow_nan=False).encode("utf-8")


def _field(body: dict, key: str, kind, check=None):
    value = body.get(key)
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise WireError("bad_schema", f"{key} = {str(value)[:40]!r} is not {getattr(kind, '__name__', kind)}")
    if check is not None and not check(value):
        raise WireError("bad_schema", f"{key} = {str(value)[:40]!r} is out of range")
    return value


def _array(body: dict, key: str, dtype: str, count: int) -> np.ndarray:
    try:
        raw = base64.b64decode(_field(body, key, str), validate=True)
    except (binascii.Error, ValueError):
        raise WireError("bad_schema", f"{key} is not base64") from None
    if len(raw) != count * np.dtype(dtype).itemsize:
        raise WireError("bad_schema", f"{key} holds {len(raw)} bytes, expected {count * np.dtype(dtype).itemsize}")
    return np.frombuffer(raw, dtype=dtype)


def decode_roadmap(payload: bytes, expect_map_id: str) -> RoadmapMessage:
    """Parse and check everything a robot relies on; any doubt raises WireError and nothing is used."""
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise WireError("too_large", f"{len(payload)} bytes")
    try:
        body = json.loads(payload, parse_constant=lambda name: (_ for _ in ()).throw(ValueError(name)))
    except (ValueError, UnicodeDecodeError) as exc:
        raise WireError("bad_json", str(exc)[:80]) from None
    if not isinstance(body, dict) or body.get("format") != FORMAT:
        raise WireError("bad_schema", f"not a {FORMAT} message")
    if _field(body, "map_id", str) != expect_map_id:
        raise WireError("wrong_map", f"roadmap is for map {body['map_id']!r}, not {expect_map_id!r}")
    map_version = _field(body, "map_version", int, lambda v: v >= 1)
    generation = _field(body, "generation", int, lambda v: v >= 1)
    kind = _field(body, "kind", str, lambda v: v in KINDS)
    radius = _field(body, "robot_radius_m", (int, float), lambda v: math.isfinite(v) and 0.01 <= v <= 5.0)
    clearance = _field(body, "clearance_m", (int, float), lambda v: math.isfinite(v) and radius <= v <= radius + 1.0)
    checked = _field(body, "edges_checked", bool)
    n = _field(body, "node_count", int, lambda v: 0 <= v <= MAX_NODES)
    m = _field(body, "edge_count", int, lambda v: 0 <= v <= MAX_EDGES)
    index_bytes = _field(body, "edge_index_bytes", int, lambda v: v in (2, 4))
    nodes = _array(body, "nodes_f32le", "<f4", 2 * n).reshape(n, 2)
    edges = _array(body, "edges_le", "<u2" if index_bytes == 2 else "<u4", 2 * m).reshape(m, 2).astype(np.int64)
    if not np.isfinite(nodes).all():
        raise WireError("bad_values", "a node coordinate is NaN or infinite")
    if m and (edges.max() >= n or (edges[:, 0] >= edges[:, 1]).any()):
        raise WireError("bad_values", "an edge index is out of range or not ordered i < j")
    world_dict = _field(body, "world", dict)
    try:
        world = world_from_dict(world_dict, f"roadmap {expect_map_id}")
    except WorldError as exc:
        raise WireError("bad_world", str(exc)) from None
    if world.bounds is None:
        raise WireError("bad_world", "the map has no bounds")
    b = world.bounds
    slack = 1e-3
    if n and ((nodes[:, 0] < b.x_min_m - slack).any() or (nodes[:, 0] > b.x_max_m + slack).any()
              or (nodes[:, 1] < b.y_min_m - slack).any() or (nodes[:, 1] > b.y_max_m + slack).any()):
        raise WireError("bad_values", "a node lies outside the map's bounds")
    roadmap = Roadmap(nodes.copy(), edges, kind, float(radius), float(clearance), checked)
    return RoadmapMessage(expect_map_id, map_version, generation, roadmap, world, world_dict, len(payload))

