"""The study's workspaces: scenarios and seeded random maps, with queries, optima and unknown obstacles."""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

import numpy as np

from host.cloud.shared.geometry import ObstacleSet
from host.cloud.study.maps import free_queries, random_world_dict
from host.cloud.study.optimum import VisibilityGraph
from host.world.load import scenario_path, world_from_dict

# Obstacles the roadmap does not know, dropped on the optimal path at 1/3 and 2/3 of its length.
CHANGE_RADIUS_M = 0.25
CHANGE_FRACTIONS = (1 / 3, 2 / 3)


@dataclass(frozen=True)
class Query:
    start: tuple[float, float]
    goal: tuple[float, float]
    optimum_m: float                       # lower bound by the inscribed visibility graph (see optimum.py)
    optimum_upper_m: float
    added: tuple[tuple[float, float, float], ...]   # the unknown circles (x, y, r) of the change test
    changed_optimum_m: float


@dataclass(frozen=True)
class MapCase:
    name: str
    world: dict
    queries: tuple[Query, ...]


def world_dict_of(name: str) -> dict:
    """"random:SEED" or a scenario name / TOML path, as a world dict."""
    if name.startswith("random:"):
        return random_world_dict(int(name.split(":", 1)[1]))
    return tomllib.loads(scenario_path(name).read_text(encoding="utf-8"))


def _points_along(path: np.ndarray, fractions) -> list[np.ndarray]:
    hops = np.hypot(*np.diff(path, axis=0).T)
    cumulative = np.concatenate([[0.0], np.cumsum(hops)])
    points = []
    for f in fractions:
        s = f * cumulative[-1]
        k = min(int(np.searchsorted(cumulative, s, side="right")) - 1, len(hops) - 1)
        u = (s - cumulative[k]) / hops[k] if hops[k] > 0 else 0.0
        points.append(path[k] + u * (path[k + 1] - path[k]))
    return points


def prepare_map(name: str, query_count: int, clearance_m: float, seed: int = 0) -> MapCase:
    """The map's own start -> goal (if it has a goal) plus random free queries, each with its optima."""
    world_dict = world_dict_of(name)
    world = world_from_dict(world_dict, name)
    obstacles = ObstacleSet.from_world(world)
    b = world.bounds
    min_length = 0.4 * math.hypot(b.x_max_m - b.x_min_m, b.y_max_m - b.y_min_m)
    pairs = [] if world.goal is None else [((world.start.x_m, world.start.y_m), (world.goal.x_m, world.goal.y_m))]
    pairs += free_queries(obstacles, clearance_m, query_count - len(pairs), seed, min_length)
    inner = VisibilityGraph(obstacles, clearance_m)
    outer = VisibilityGraph(obstacles, clearance_m, outer=True)
    queries = []
    for start, goal in pairs:
        optimum, path = inner.path(start, goal)
        added: list[tuple[float, float, float]] = []
        changed = math.inf
        if math.isfinite(optimum) and len(path) >= 2:
            for p in _points_along(path, CHANGE_FRACTIONS):
                if min(math.dist(p, start), math.dist(p, goal)) > CHANGE_RADIUS_M + clearance_m + 0.05:
                    added.append((float(p[0]), float(p[1]), CHANGE_RADIUS_M))
            changed_world = obstacles.with_circles(np.array(added)) if added else obstacles
            changed = VisibilityGraph(changed_world, clearance_m).length(start, goal)
        queries.append(Query(start, goal, optimum, outer.length(start, goal), tuple(added), changed))
    return MapCase(name, world_dict, tuple(queries))
