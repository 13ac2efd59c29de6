"""The robot side's planner: path queries on a cached roadmap, with edges pruned where obstacles appear."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from host.cloud.robot.shortcut import path_length_m, shortcut
from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.roadmap import Roadmap

# Start and goal are joined to their k nearest visible nodes; when none of them is visible the
# search widens up to _MAX_CONNECT before the query fails.
CONNECT_K = 10
_MAX_CONNECT = 80
# Lazy roadmaps: give up after this many rounds of "find a path, drop its colliding edges".
_MAX_LAZY_ROUNDS = 60


@dataclass(frozen=True)
class PathResult:
    """A query's answer: waypoints (w, 2) in metres from start to goal, or ok False and the reason."""

    ok: bool
    waypoints: np.ndarray
    length_m: float
    raw_length_m: float
    reason: str
    query_s: float


class RoadmapPlanner:
    """Answers queries on one roadmap; block_*() removes the edges a newly found obstacle cuts."""

    def __init__(self, roadmap: Roadmap, obstacles: ObstacleSet):
        self.roadmap = roadmap
        self.obstacles = obstacles
        self.clearance_m = roadmap.clearance_m
        self.nodes = roadmap.nodes.astype(float)
        self.edges = roadmap.edges
        a, b = self.nodes[self.edges[:, 0]], self.nodes[self.edges[:, 1]]
        # A tiny floor: scipy's sparse graphs drop explicit zero weights, which would cut an edge.
        self.edge_length_m = np.maximum(np.hypot(*(b - a).T), 1e-9)
        self.alive = np.ones(len(self.edges), dtype=bool)
        self.edge_checked = np.full(len(self.edges), roadmap.edges_checked)
        self.tree = cKDTree(self.nodes) if len(self.nodes) else None

    @property
    def alive_edge_count(self) -> int:
        return int(self.alive.sum())

    def _prune(self, local: ObstacleSet) -> int:
        idx = np.flatnonzero(self.alive)
        cut = ~local.segments_clear(self.nodes[self.edges[idx, 0]], self.nodes[self.edges[idx, 1]], self.clearance_m)
        self.alive[idx[cut]] = False
        return int(cut.sum())

    def block_circle(self, x_m: float, y_m: float, radius_m: float) -> int:
        """Adds a round obstacle; returns how many edges it removed."""
        return self.block(np.array([[x_m, y_m, radius_m]]), np.zeros((0, 4)))

    def block_segment(self, x1_m: float, y1_m: float, x2_m: float, y2_m: float) -> int:
        """Adds a thin obstacle (a wall seen by the sonars); returns how many edges it removed."""
        return self.block(np.zeros((0, 3)), np.array([[x1_m, y1_m, x2_m, y2_m]]))

    def block(self, circles: np.ndarray, segments: np.ndarray) -> int:
        """Adds obstacles found together (a burst of echoes): one pass over the edges for all of them."""
        circles, segments = np.asarray(circles, float).reshape(-1, 3), np.asarray(segments, float).reshape(-1, 4)
        if len(circles):
            self.obstacles = self.obstacles.with_circles(circles)
        if len(segments):
            self.obstacles = self.obstacles.with_segments(segments)
        return self._prune(ObstacleSet(circles, segments, (), None))

    def _connections(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """Visible nodes near `point` and their distances; None when the point itself collides."""
        own = float(self.obstacles.clearance(point[None])[0])
        if own <= self.roadmap.robot_radius_m:
            return None
        # A robot already inside its margin may still leave along hops that get no closer than it is.
        radius = min(self.clearance_m, own - 1e-3)
        k = CONNECT_K
        while self.tree is not None:
            k = min(k, len(self.nodes))
            dist, idx = self.tree.query(point, k=k)
            dist, idx = np.atleast_1d(dist), np.atleast_1d(idx)
            visible = self.obstacles.segments_clear(np.repeat(point[None], len(idx), axis=0), self.nodes[idx], radius)
            if visible.any() or k >= min(_MAX_CONNECT, len(self.nodes)):
                return idx[visible], np.maximum(dist[visible], 1e-9)
            k *= 2
        return np.zeros(0, dtype=int), np.zeros(0)

    def _search(self, s_idx, s_dist, g_idx, g_dist) -> list[int] | None:
        n = len(self.nodes)
        live = np.flatnonzero(self.alive)
        i, j, w = self.edges[live, 0], self.edges[live, 1], self.edge_length_m[live]
        rows = np.concatenate([i, j, np.full(len(s_idx), n), g_idx])
        cols = np.concatenate([j, i, s_idx, np.full(len(g_idx), n + 1)])
        data = np.concatenate([w, w, s_dist, g_dist])
        graph = csr_matrix((data, (rows, cols)), shape=(n + 2, n + 2))
        dist, pred = dijkstra(graph, directed=True, indices=n, return_predecessors=True)
        if not np.isfinite(dist[n + 1]):
            return None
        path = [n + 1]
        while path[-1] != n:
            path.append(int(pred[path[-1]]))
        return path[::-1]

    def _lazy_check(self, path: list[int]) -> bool:
        """Checks the path's unchecked roadmap edges; kills the colliding ones. True if all were clear."""
        n = len(self.nodes)
        hops = [(a, b) for a, b in zip(path[1:-2], path[2:-1]) if a < n and b < n]
        if not hops:
            return True
        a, b = np.array(hops).T
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        edge_index = self._edge_index(lo, hi)
        todo = edge_index[~self.edge_checked[edge_index]]
        if len(todo) == 0:
            return True
        clear = self.obstacles.segments_clear(self.nodes[self.edges[todo, 0]], self.nodes[self.edges[todo, 1]],
                                              self.clearance_m)
        self.edge_checked[todo] = True
        self.alive[todo[~clear]] = False
        return bool(clear.all())

    def _edge_index(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        if not hasattr(self, "_edge_keys"):
            self._edge_keys = self.edges[:, 0] * len(self.nodes) + self.edges[:, 1]
            self._edge_order = np.argsort(self._edge_keys)
        keys = lo * len(self.nodes) + hi
        pos = np.searchsorted(self._edge_keys, keys, sorter=self._edge_order)
        return self._edge_order[pos]

    def query(self, start, goal, smooth: bool = True) -> PathResult:
        """Shortest roadmap path from start to goal (x_m, y_m), shortcut on the robot's own obstacles."""
        t0 = time.perf_counter()
        start, goal = np.asarray(start, float).reshape(2), np.asarray(goal, float).reshape(2)

        def result(ok, waypoints, raw, reason):
            waypoints = np.asarray(waypoints, float).reshape(-1, 2)
            return PathResult(ok, waypoints, path_length_m(waypoints), raw, reason, time.perf_counter() - t0)

        s, g = self._connections(start), self._connections(goal)
        if s is None:
            return result(False, [], 0.0, "start_blocked")
        if g is None:
            return result(False, [], 0.0, "goal_blocked")
        direct_radius = min(self.clearance_m, float(self.obstacles.clearance(np.array([start, goal])).min()) - 1e-3)
        if self.obstacles.segments_clear(start[None], goal[None], direct_radius)[0]:
            straight = np.array([start, goal])
            return result(True, straight, path_length_m(straight), "")
        for _ in range(_MAX_LAZY_ROUNDS):
            path = self._search(*s, *g)
            if path is None:
                return result(False, [], 0.0, "no_path")
            if self.roadmap.edges_checked or self._lazy_check(path):
                break
        else:
            return result(False, [], 0.0, "no_path")
        n = len(self.nodes)
        waypoints = np.array([start] + [self.nodes[k] for k in path[1:-1] if k < n] + [goal])
        raw = path_length_m(waypoints)
        if smooth:
            waypoints = shortcut(waypoints, self.obstacles, self.clearance_m)
        return result(True, waypoints, raw, "")
