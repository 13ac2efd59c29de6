"""PRM, PRM* and lazy PRM roadmaps on scipy's cKDTree with exact swept-disc edge checks."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from host.cloud.shared.geometry import ObstacleSet

KINDS = ("prm", "prm_star", "lazy_prm")
# Draw at most this many candidate samples per requested node before giving up (cluttered maps).
_MAX_DRAWS_PER_NODE = 60


@dataclass(frozen=True)
class PlanningParams:
    """How a map's roadmap is built; the robot's radius plus a safety margin is what must stay clear."""

    kind: str = "prm"
    node_count: int = 1000
    neighbours: int | None = None  # k nearest; None: the kind's own (default_neighbours)
    robot_radius_m: float = 0.234
    margin_m: float = 0.05
    seed: int = 0
    # Share of nodes drawn just outside the obstacles' inflated boundaries (obstacle-based sampling):
    # shortest paths hug obstacles, and narrow passages get nodes that uniform sampling rarely finds.
    boundary_fraction: float = 0.3

    @property
    def clearance_m(self) -> float:
        return self.robot_radius_m + self.margin_m


@dataclass(frozen=True)
class Roadmap:
    """Nodes (n, 2) float32 in metres and undirected edges (m, 2) as node-index pairs with i < j."""

    nodes: np.ndarray
    edges: np.ndarray
    kind: str
    robot_radius_m: float
    clearance_m: float
    edges_checked: bool
    build_s: float = 0.0
    stats: dict = field(default_factory=dict)


def default_neighbours(kind: str) -> int:
    """prm: 20 (at 1000 nodes, 10 left 1 % of paths more than 10 % over the optimum; 20 none,
    docs/cloud.md). lazy_prm: 10 (with 20, more of each path's unchecked edges collide and 4 %
    of queries ran out of lazy rounds)."""
    return 20 if kind == "prm" else 10


def prm_star_neighbours(node_count: int) -> int:
    """k of k-nearest PRM* in the plane: k = e (1 + 1/d) ln n with d = 2 (Karaman and Frazzoli 2011)."""
    return max(2, math.ceil(math.e * 1.5 * math.log(max(node_count, 2))))


def sample_free(obstacles: ObstacleSet, count: int, clearance_m: float, rng: np.random.Generator) -> np.ndarray:
    """`count` uniform samples of the sampling box at least clearance_m from every obstacle (fewer if cramped)."""
    x0, x1, y0, y1 = obstacles.sampling_box(clearance_m)
    if x1 <= x0 or y1 <= y0:
        return np.zeros((0, 2))
    found: list[np.ndarray] = []
    have, draws = 0, 0
    while have < count and draws < count * _MAX_DRAWS_PER_NODE:
        batch = max(64, 2 * (count - have))
        pts = np.column_stack([rng.uniform(x0, x1, batch), rng.uniform(y0, y1, batch)])
        draws += batch
        pts = pts[obstacles.clearance(pts) >= clearance_m]
        found.append(pts[: count - have])
        have += len(found[-1])
    return np.vstack(found) if found else np.zeros((0, 2))


def sample_near_boundaries(obstacles: ObstacleSet, count: int, clearance_m: float,
                           rng: np.random.Generator) -> np.ndarray:
    """Up to `count` free points 1-60 mm outside the inflated boundary of randomly chosen obstacles."""
    n_circles, n_segments = len(obstacles.circles), len(obstacles.segments)
    if count <= 0 or n_circles + n_segments == 0:
        return np.zeros((0, 2))
    found: list[np.ndarray] = []
    have, draws = 0, 0
    while have < count and draws < count * _MAX_DRAWS_PER_NODE:
        batch = max(64, 2 * (count - have))
        draws += batch
        which = rng.integers(0, n_circles + n_segments, batch)
        gap = clearance_m + rng.uniform(0.001, 0.06, batch)
        angle = rng.uniform(0.0, 2.0 * np.pi, batch)
        offset = np.column_stack([np.cos(angle), np.sin(angle)])
        # A circle's ring, or a point along a segment pushed out sideways (the ends get round caps).
        base = np.zeros((batch, 2))
        is_circle = which < n_circles
        c = obstacles.circles[which[is_circle]] if n_circles else np.zeros((0, 3))
        base[is_circle] = c[:, :2]
        gap[is_circle] += c[:, 2]
        s = obstacles.segments[which[~is_circle] - n_circles] if n_segments else np.zeros((0, 4))
        u = rng.uniform(0.0, 1.0, len(s))[:, None]
        base[~is_circle] = s[:, 0:2] + u * (s[:, 2:4] - s[:, 0:2])
        pts = base + gap[:, None] * offset
        x0, x1, y0, y1 = obstacles.sampling_box(clearance_m)
        inside = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
        pts = pts[inside]
        pts = pts[obstacles.clearance(pts) >= clearance_m]
        found.append(pts[: count - have])
        have += len(found[-1])
    return np.vstack(found) if found else np.zeros((0, 2))


def knn_pairs(nodes: np.ndarray, k: int) -> np.ndarray:
    """Unique undirected pairs (i < j) joining each node to its k nearest others."""
    if len(nodes) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    k = min(k, len(nodes) - 1)
    _, idx = cKDTree(nodes).query(nodes, k=k + 1)
    i = np.repeat(np.arange(len(nodes)), k)
    j = idx[:, 1:].reshape(-1)
    pairs = np.column_stack([np.minimum(i, j), np.maximum(i, j)])
    return np.unique(pairs, axis=0)


def build_roadmap(obstacles: ObstacleSet, params: PlanningParams) -> Roadmap:
    """Sample params.node_count free nodes, join k nearest neighbours, keep the edges the robot can sweep.

    prm: k = params.neighbours (or the kind's default); prm_star: k from prm_star_neighbours(n),
    which makes the roadmap's paths converge to the optimum as n grows; lazy_prm: prm's edges
    left unchecked, so the robot checks only the edges of the paths it finds (cheap precompute,
    more work per query).
    """
    if params.kind not in KINDS:
        raise ValueError(f"unknown roadmap kind {params.kind!r} (known: {', '.join(KINDS)})")
    t0 = time.perf_counter()
    rng = np.random.default_rng(params.seed)
    near = sample_near_boundaries(obstacles, round(params.node_count * params.boundary_fraction),
                                  params.clearance_m, rng)
    nodes = np.vstack([near, sample_free(obstacles, params.node_count - len(near), params.clearance_m, rng)])
    t_sample = time.perf_counter()
    k = prm_star_neighbours(len(nodes)) if params.kind == "prm_star" else (params.neighbours
                                                                          or default_neighbours(params.kind))
    pairs = knn_pairs(nodes, k)
    t_knn = time.perf_counter()
    checked = params.kind != "lazy_prm"
    if checked and len(pairs):
        pairs = pairs[obstacles.segments_clear(nodes[pairs[:, 0]], nodes[pairs[:, 1]], params.clearance_m)]
    t_end = time.perf_counter()
    stats = {"sample_s": t_sample - t0, "knn_s": t_knn - t_sample, "edge_check_s": t_end - t_knn, "k": k}
    return Roadmap(nodes.astype(np.float32), pairs.astype(np.int64).reshape(-1, 2), params.kind,
                   params.robot_radius_m, params.clearance_m, checked, t_end - t0, stats)
