"""Seeded random workspaces for the study and the bench: a 10 m x 10 m floor with round and box obstacles."""
from __future__ import annotations

import numpy as np

from host.world.load import World, world_from_dict

START_M = (0.6, 0.6)
GOAL_M = (9.4, 9.4)


def random_world_dict(seed: int, size_m: float = 10.0, obstacle_count: int = 20, keep_clear_m: float = 0.6) -> dict:
    """A world dict (the scenarios' TOML structure): 2/3 circles, 1/3 axis-aligned boxes, none near start or goal.

    Obstacles may overlap (walls of clutter, dead ends), which is what makes a roadmap work.
    """
    rng = np.random.default_rng(seed)
    start, goal = np.array(START_M) * size_m / 10.0, np.array(GOAL_M) * size_m / 10.0
    circles, polygons = [], []
    while len(circles) + len(polygons) < obstacle_count:
        centre = rng.uniform(0.1 * size_m, 0.9 * size_m, 2)
        if len(circles) < obstacle_count * 2 // 3:
            radius = float(rng.uniform(0.2, 0.6))
            reach = radius
        else:
            half = rng.uniform(0.2, 0.6, 2)
            reach = float(np.hypot(*half))
        if min(np.hypot(*(centre - start)), np.hypot(*(centre - goal))) < reach + keep_clear_m:
            continue
        if len(circles) < obstacle_count * 2 // 3:
            circles.append({"x_m": float(centre[0]), "y_m": float(centre[1]), "radius_m": radius})
        else:
            x0, y0, x1, y1 = (*(centre - half), *(centre + half))
            polygons.append({"points": [[float(x0), float(y0)], [float(x1), float(y0)],
                                        [float(x1), float(y1)], [float(x0), float(y1)]]})
    return {
        "name": f"random_{seed}",
        "description": f"Seeded random {size_m:g} m x {size_m:g} m floor with {obstacle_count} obstacles (seed {seed}).",
        "bounds": {"x_min_m": 0.0, "x_max_m": size_m, "y_min_m": 0.0, "y_max_m": size_m, "walls_at_bounds": False},
        "start": {"x_m": float(start[0]), "y_m": float(start[1])},
        "goal": {"x_m": float(goal[0]), "y_m": float(goal[1])},
        "circle": circles,
        "polygon": polygons,
    }


def random_world(seed: int, **kwargs) -> World:
    return world_from_dict(random_world_dict(seed, **kwargs), f"random_{seed}")


def free_queries(obstacles, clearance_m: float, count: int, seed: int, min_length_m: float = 2.0):
    """`count` (start, goal) pairs of free points at least min_length_m apart, seeded."""
    from host.cloud.shared.roadmap import sample_free

    rng = np.random.default_rng(seed)
    points = sample_free(obstacles, 8 * count, clearance_m + 1e-3, rng)
    pairs = []
    for a, b in zip(points[0::2], points[1::2]):
        if np.hypot(*(a - b)) >= min_length_m:
            pairs.append((tuple(map(float, a)), tuple(map(float, b))))
        if len(pairs) == count:
            break
    return pairs
