"""The optimum for the study: shortest collision-free path length by a visibility graph of inflated obstacles.

Every obstacle grown by the clearance (robot radius plus margin) is convex or a union of convex
pieces: a circle becomes a disc, a wall or polygon edge a stadium (a polygon's interior needs no
piece of its own: a straight hop into it must cross its inflated boundary). Each piece is
replaced by a polygon of `sides` sides: inscribed (vertices on the true boundary), the pieces are
slightly smaller than the truth and the shortest path is a LOWER bound of the optimum; grown by
1/cos(pi/sides) they contain the truth and give an UPPER bound. Shortest paths among convex
polygons bend only at vertices where they are tangent, so the graph keeps only hops tangent at
both ends, then drops those that pass through a piece's interior (Cyrus-Beck clipping).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull

from host.cloud.shared.geometry import ObstacleSet, points_in_polygon

_EPS_M = 1e-7
_BLOCK = 1024


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


def inflated_pieces(obstacles: ObstacleSet, clearance_m: float, sides: int, outer: bool) -> list[np.ndarray]:
    """Counter-clockwise convex polygons covering (outer) or inscribed in (not outer) the inflated obstacles."""
    angles = 2.0 * math.pi * np.arange(sides) / sides
    ring = np.column_stack([np.cos(angles), np.sin(angles)]) * (1.0 / math.cos(math.pi / sides) if outer else 1.0)
    pieces = [np.array([x, y]) + (r + clearance_m) * ring for x, y, r in obstacles.circles]
    for x1, y1, x2, y2 in obstacles.segments:
        cloud = np.vstack([np.array([x1, y1]) + clearance_m * ring, np.array([x2, y2]) + clearance_m * ring])
        pieces.append(cloud[ConvexHull(cloud).vertices])  # 2-D hull vertices come counter-clockwise
    return pieces


def _strictly_inside(points: np.ndarray, piece: np.ndarray) -> np.ndarray:
    v, w = piece, np.roll(piece, -1, axis=0)
    side = _cross((w - v)[:, 0], (w - v)[:, 1], points[:, None, 0] - v[:, 0], points[:, None, 1] - v[:, 1])
    return (side > _EPS_M).all(axis=1)


def _blocked(p: np.ndarray, q: np.ndarray, pieces: list[np.ndarray]) -> np.ndarray:
    """True where segment p-q passes through the interior of any piece (touching a boundary is allowed)."""
    blocked = np.zeros(len(p), dtype=bool)
    length = np.maximum(np.hypot(*(q - p).T), _EPS_M)
    for piece in pieces:
        v, e = piece, np.roll(piece, -1, axis=0) - piece
        a = _cross(e[:, 0], e[:, 1], p[:, None, 0] - v[:, 0], p[:, None, 1] - v[:, 1])
        b = _cross(e[:, 0], e[:, 1], (q - p)[:, None, 0], (q - p)[:, None, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -a / b
        t_lo = np.maximum(0.0, np.where(b > 0, t, -np.inf).max(axis=1))
        t_hi = np.minimum(1.0, np.where(b < 0, t, np.inf).min(axis=1))
        parallel_outside = ((np.abs(b) <= 0) & (a <= 0)).any(axis=1)
        blocked |= ~parallel_outside & ((t_hi - t_lo) * length > _EPS_M)
    return blocked


class VisibilityGraph:
    """The tangent visibility graph among inflated obstacles; length() adds a start and a goal."""

    def __init__(self, obstacles: ObstacleSet, clearance_m: float, sides: int = 32, outer: bool = False):
        self.obstacles, self.clearance_m = obstacles, clearance_m
        self.pieces = inflated_pieces(obstacles, clearance_m, sides, outer)
        verts, prev, nxt, owner = [], [], [], []
        for k, piece in enumerate(self.pieces):
            verts.append(piece)
            prev.append(np.roll(piece, 1, axis=0))
            nxt.append(np.roll(piece, -1, axis=0))
            owner.append(np.full(len(piece), k))
        if verts:
            v, self.prev, self.next, owner = map(np.concatenate, (verts, prev, nxt, owner))
        else:
            v, self.prev, self.next, owner = (np.zeros((0, 2)),) * 3 + (np.zeros(0, dtype=int),)
        keep = self._free(v, owner)
        self.vertices, self.prev, self.next = v[keep], self.prev[keep], self.next[keep]
        self._edges = self._vertex_edges()

    def _free(self, points: np.ndarray, owner: np.ndarray | None = None) -> np.ndarray:
        ok = np.ones(len(points), dtype=bool)
        for k, piece in enumerate(self.pieces):
            inside = _strictly_inside(points, piece)
            ok &= ~inside if owner is None else ~(inside & (owner != k))
        for polygon in self.obstacles.polygons:
            ok &= ~points_in_polygon(points, polygon)
        if self.obstacles.box is not None:
            x0, x1, y0, y1 = self.obstacles.sampling_box(self.clearance_m)
            ok &= (points[:, 0] >= x0) & (points[:, 0] <= x1) & (points[:, 1] >= y0) & (points[:, 1] <= y1)
        return ok

    def _tangent(self, at: np.ndarray, to: np.ndarray) -> np.ndarray:
        """At vertex indices `at`: the line towards points `to` leaves both neighbouring vertices on one side."""
        v = self.vertices[at]
        d = to - v
        s1 = _cross(d[:, 0], d[:, 1], *(self.prev[at] - v).T)
        s2 = _cross(d[:, 0], d[:, 1], *(self.next[at] - v).T)
        return s1 * s2 >= -_EPS_M

    def _vertex_edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i, j = np.triu_indices(len(self.vertices), k=1)
        keep = self._tangent(i, self.vertices[j]) & self._tangent(j, self.vertices[i])
        i, j = i[keep], j[keep]
        clear = np.concatenate([~_blocked(self.vertices[i[s:s + _BLOCK]], self.vertices[j[s:s + _BLOCK]], self.pieces)
                                for s in range(0, len(i), _BLOCK)] or [np.zeros(0, dtype=bool)])
        i, j = i[clear], j[clear]
        return i, j, np.hypot(*(self.vertices[i] - self.vertices[j]).T)

    def _point_edges(self, point: np.ndarray, node: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(self.vertices)
        idx = np.arange(n)
        idx = idx[self._tangent(idx, np.repeat(point[None], n, axis=0))]
        idx = idx[~_blocked(np.repeat(point[None], len(idx), axis=0), self.vertices[idx], self.pieces)]
        return np.full(len(idx), node), idx, np.hypot(*(self.vertices[idx] - point).T)

    def length(self, start, goal) -> float:
        """Shortest path length (m) from start to goal; inf when none exists or an end is not free."""
        return self.path(start, goal)[0]

    def path(self, start, goal) -> tuple[float, np.ndarray]:
        """(length, waypoints) of the shortest path; (inf, empty) when there is none."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        if not self._free(np.array([start, goal])).all():
            return math.inf, np.zeros((0, 2))
        if not _blocked(start[None], goal[None], self.pieces)[0]:
            return float(np.hypot(*(goal - start))), np.array([start, goal])
        n = len(self.vertices)
        parts = [self._edges, self._point_edges(start, n), self._point_edges(goal, n + 1)]
        i = np.concatenate([p[0] for p in parts])
        j = np.concatenate([p[1] for p in parts])
        w = np.maximum(np.concatenate([p[2] for p in parts]), 1e-12)
        graph = csr_matrix((w, (i, j)), shape=(n + 2, n + 2))
        dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
        if not np.isfinite(dist[n + 1]):
            return math.inf, np.zeros((0, 2))
        chain = [n + 1]
        while chain[-1] != n:
            chain.append(int(pred[chain[-1]]))
        points = {n: start, n + 1: goal}
        return float(dist[n + 1]), np.array([points.get(k, self.vertices[k] if k < n else None) for k in chain[::-1]])


def optimum_bounds(obstacles: ObstacleSet, clearance_m: float, queries, sides: int = 32) -> list[tuple[float, float]]:
    """(lower, upper) bounds of the optimal path length for each (start, goal) query."""
    inner = VisibilityGraph(obstacles, clearance_m, sides, outer=False)
    outer = VisibilityGraph(obstacles, clearance_m, sides, outer=True)
    return [(inner.length(s, g), outer.length(s, g)) for s, g in queries]
