"""Seeded random worlds on drawn tracks: a stroke (drawn_strokes.py) in the paper's room, 1-3 obstacles on or beside it.

One seed gives one stroke and one set of obstacles, the same on open floor and in the walled
room (scenarios/two_obstacles_lab.toml's bounds): the stroke is placed inside the room with a
margin either way, so the two sets differ by the walls alone.
"""
from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

import numpy as np

from host.eval.drawn_strokes import KIND_WEIGHTS, KINDS, max_curvature_per_m, smooth_curve, write_drawn_csv

ROOM = "two_obstacles_lab"  # the random rooms' bounds, as host/eval/avoidance_runs.py's
WALL_MARGIN_M = 0.4  # the stroke keeps this far inside the walls: the robot's disc and its clearance, and some room
OBSTACLE_COUNT = (1, 3)
OBSTACLE_RADIUS_M = (0.05, 0.40)
BESIDE_M = 0.30  # an obstacle beside the stroke leaves at most this gap between them
ON_STROKE_FRACTION = 0.6  # of the obstacles, this part has the stroke through it; the rest are beside it
# An obstacle's surface is at least the robot's radius and this from the start, and from the track's
# end: the robot does not stand in it at the start, and the goal a person draws is free floor.
START_CLEARANCE_M = 0.05
ROTATIONS = 24  # headings tried to fit a stroke in the room


@dataclass(frozen=True)
class DrawnWorld:
    seed: int
    kind: str  # open | closed | crossing
    room: bool
    world_path: pathlib.Path  # the TOML world for emu://
    stroke_path: pathlib.Path  # the drawn CSV, as a user's file
    trajectory: object  # the stroke loaded by host/planner/drawn.py
    start_xy: tuple[float, float]
    circles: tuple[tuple[float, float, float], ...]  # (x, y, radius), m
    bounds: tuple[float, float, float, float]  # the room's x_min, x_max, y_min, y_max

    @property
    def track(self) -> np.ndarray:
        """The drawn track where the robot drives it (the trajectory placed at the start)."""
        return np.asarray(self.trajectory.xy) + np.asarray(self.start_xy)

    def world(self):
        from host.world.load import load_world

        return load_world(self.world_path)


def room_bounds() -> tuple[float, float, float, float]:
    from host.world.load import load_world, scenario_path

    b = load_world(scenario_path(ROOM)).bounds
    return (b.x_min_m, b.x_max_m, b.y_min_m, b.y_max_m)


def _place_in_room(rng: np.random.Generator, curve: np.ndarray, bounds) -> tuple[np.ndarray, np.ndarray] | None:
    """The curve turned and moved to lie within the room less its margin, or None if no heading fits."""
    x0, x1, y0, y1 = bounds[0] + WALL_MARGIN_M, bounds[1] - WALL_MARGIN_M, bounds[2] + WALL_MARGIN_M, bounds[3] - WALL_MARGIN_M
    first = rng.uniform(0, 2 * math.pi)
    for k in range(ROTATIONS):
        a = first + 2 * math.pi * k / ROTATIONS
        turned = curve @ np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
        lo, hi = turned.min(axis=0), turned.max(axis=0)
        if hi[0] - lo[0] <= x1 - x0 and hi[1] - lo[1] <= y1 - y0:
            start = np.array([rng.uniform(x0 - lo[0], x1 - hi[0]), rng.uniform(y0 - lo[1], y1 - hi[1])])
            return turned, start
    return None


def _normals(track: np.ndarray) -> np.ndarray:
    d = np.gradient(track, axis=0)
    d /= np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    return np.stack([-d[:, 1], d[:, 0]], axis=1)


def _obstacles(rng: np.random.Generator, track: np.ndarray, robot_radius_m: float, bounds) -> list[tuple[float, float, float]]:
    """1-3 circles centred on the stroke (it passes through them) or beside it (a gap of 0-0.3 m),
    clear of the robot at the start and at the end, inside the room."""
    normals = _normals(track)
    ends = (track[0], track[-1])
    circles = []
    for _ in range(int(rng.integers(OBSTACLE_COUNT[0], OBSTACLE_COUNT[1] + 1))):
        while True:
            r = rng.uniform(*OBSTACLE_RADIUS_M)
            i = int(rng.integers(0, len(track)))
            on = rng.random() < ON_STROKE_FRACTION
            offset = rng.uniform(-r, r) if on else rng.choice([-1, 1]) * (r + rng.uniform(0.0, BESIDE_M))
            c = track[i] + offset * normals[i]
            inside = (bounds[0] + r <= c[0] <= bounds[1] - r) and (bounds[2] + r <= c[1] <= bounds[3] - r)
            if inside and all(math.dist(c, p) - r >= robot_radius_m + START_CLEARANCE_M for p in ends):
                circles.append((round(float(c[0]), 3), round(float(c[1]), 3), round(float(r), 3)))
                break
    return circles


def _world_toml(seed: int, kind: str, room: bool, start, circles, bounds, goal) -> str:
    lines = [f'name = "drawn{seed}{"_room" if room else ""}"',
             f'description = "seeded random {kind} drawn stroke with {len(circles)} obstacles on or beside it"',
             "[start]", f"x_m = {start[0]:.4f}", f"y_m = {start[1]:.4f}", "heading_deg = 0.0",
             "[goal]", f"x_m = {goal[0]:.4f}", f"y_m = {goal[1]:.4f}"]
    if room:
        lines += ["[bounds]", f"x_min_m = {bounds[0]}", f"x_max_m = {bounds[1]}", f"y_min_m = {bounds[2]}",
                  f"y_max_m = {bounds[3]}", "walls_at_bounds = true"]
    for x, y, r in circles:
        lines += ["[[circle]]", f"x_m = {x}", f"y_m = {y}", f"radius_m = {r}"]
    return "\n".join(lines) + "\n"


def drawn_world(directory: pathlib.Path, seed: int, room: bool, robot, speed_m_s: float) -> DrawnWorld:
    """The world of `seed` (the same stroke and obstacles with room True or False), its files in directory."""
    from host.planner.drawn import load_drawn

    rng = np.random.default_rng(seed)
    bounds = room_bounds()
    kind = str(rng.choice(KINDS, p=KIND_WEIGHTS))
    kappa_max = max_curvature_per_m(robot, speed_m_s)
    placed = None
    while placed is None:
        placed = _place_in_room(rng, smooth_curve(rng, kind, kappa_max), bounds)
    curve, start = placed[0], np.round(placed[1], 4)  # as the world file gives it
    tag = f"drawn{seed}{'_room' if room else ''}"
    stroke_path = write_drawn_csv(directory / f"{tag}.csv", rng, curve)
    trajectory = load_drawn(stroke_path, robot, speed_m_s)
    track = np.asarray(trajectory.xy) + start
    circles = _obstacles(rng, track, robot.body.radius_m, bounds)
    world_path = directory / f"{tag}.toml"
    world_path.write_text(_world_toml(seed, kind, room, start, circles, bounds, track[-1]))
    return DrawnWorld(seed, kind, room, world_path, stroke_path, trajectory, (float(start[0]), float(start[1])),
                      tuple(circles), bounds)
