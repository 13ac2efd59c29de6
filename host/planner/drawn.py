"""Drawn trajectories as the paper's drawing mode records them: sampled points from CSV or JSON.

CSV: a header with x_px,y_px (screen pixels, y down) or x_m,y_m; optional t_ms. Pixel files give
their scale in a `# scale_m_per_px = 0.01` comment line or a scale_m_per_px column. JSON:
{"points": [[x, y], ...], "units": "px" | "m", "scale_m_per_px": 0.01}. The points are
resampled every 2 cm along the stroke, smoothed (a finger's jitter is not a path), and
time-parameterised within the robot's speed and acceleration limits; the trajectory starts
at the first point, which is placed where the robot stands. A stroke longer than the robot's
reach (`limits.max_track_length_m`), or in a world with bounds one that reaches farther from its
start than the world's diagonal, is refused before it is resampled: resampling allocates a
point every 2 cm, so a coordinate of 1e300 would never end.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

from host.planner.trajectory import TrajectoryError, from_path
from host.textfile import parse_json, read_text

RESAMPLE_M = 0.02
MIN_POINTS = 3
MAX_POINTS = 100_000
SMOOTH_PASSES = 3


def _read_csv(path: Path):
    text = read_text(path, str(path), TrajectoryError)
    scale = None
    lines = []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            key, _, value = stripped[1:].partition("=")
            if key.strip() == "scale_m_per_px":
                scale = _number(value.strip(), path, "scale_m_per_px")
            continue
        if stripped:
            lines.append(line)
    rows = list(csv.DictReader(lines))
    if not rows:
        raise TrajectoryError(f"{path}: no points")
    fields = set(rows[0])
    if {"x_m", "y_m"} <= fields:
        return [(_number(r["x_m"], path, "x_m"), _number(r["y_m"], path, "y_m")) for r in rows], "m", None
    if {"x_px", "y_px"} <= fields:
        if scale is None and rows[0].get("scale_m_per_px"):
            scale = _number(rows[0]["scale_m_per_px"], path, "scale_m_per_px")
        return [(_number(r["x_px"], path, "x_px"), _number(r["y_px"], path, "y_px")) for r in rows], "px", scale
    raise TrajectoryError(f"{path}: needs columns x_m,y_m or x_px,y_px (found {', '.join(sorted(fields))})")


def _read_json(path: Path):
    data = parse_json(read_text(path, str(path), TrajectoryError), str(path), TrajectoryError)
    if not isinstance(data, dict) or not isinstance(data.get("points"), list):
        raise TrajectoryError(f'{path}: expected {{"points": [[x, y], ...], "units": "m" or "px"}}')
    units = data.get("units", "m")
    if units not in ("m", "px"):
        raise TrajectoryError(f'{path}: units must be "m" or "px", not {units!r}')
    points = []
    for i, p in enumerate(data["points"]):
        if not isinstance(p, (list, tuple)) or len(p) != 2:
            raise TrajectoryError(f"{path}: points[{i}] must be [x, y]")
        points.append((_number(p[0], path, f"points[{i}][0]"), _number(p[1], path, f"points[{i}][1]")))
    scale = data.get("scale_m_per_px")
    return points, units, None if scale is None else _number(scale, path, "scale_m_per_px")


def _number(value, path, name) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{path}: {name} = {value!r} is not a number") from None
    if not math.isfinite(x):
        raise TrajectoryError(f"{path}: {name} = {value!r} is not a finite number")
    return x


def resample(points, step_m: float):
    """Points every step_m along the polyline (first and last kept)."""
    out = [points[0]]
    carry = 0.0
    for a, b in zip(points, points[1:]):
        seg = math.dist(a, b)
        pos = step_m - carry
        while pos <= seg:
            f = pos / seg
            out.append((a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])))
            pos += step_m
        carry = seg - (pos - step_m)
    if math.dist(out[-1], points[-1]) > 1e-9:
        out.append(points[-1])
    return out


def smooth(points, passes: int = SMOOTH_PASSES):
    for _ in range(passes):
        points = [points[0]] + [((a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3)
                                for a, b, c in zip(points, points[1:], points[2:])] + [points[-1]]
    return points


def _check_reach(path, points, robot, world) -> float:
    """The stroke's length, after refusing one beyond the robot's or the world's reach (one pass,
    nothing allocated: overflowing steps are infinite and so beyond any reach)."""
    limit = robot.limits.max_track_length_m
    length = 0.0
    for i, (a, b) in enumerate(zip(points, points[1:])):
        length += math.dist(a, b)
        if not length <= limit:  # also NaN
            raise TrajectoryError(f"{path}: the stroke runs beyond the robot's reach: {length:.4g} m by point {i + 2}, "
                                  f"over limits.max_track_length_m = {limit:g} m of the robot description")
    bounds = getattr(world, "bounds", None)
    if bounds is not None:
        size_m = math.hypot(bounds.x_max_m - bounds.x_min_m, bounds.y_max_m - bounds.y_min_m)
        x0, y0 = points[0]
        farthest = max(math.hypot(x - x0, y - y0) for x, y in points)
        if farthest > size_m:
            raise TrajectoryError(
                f"{path}: the stroke reaches {farthest:.1f} m from its start, beyond the world {world.name} "
                f"({bounds.x_max_m - bounds.x_min_m:g} m x {bounds.y_max_m - bounds.y_min_m:g} m, "
                f"{size_m:.1f} m corner to corner)")
    return length


def load_drawn(path, robot, speed_m_s: float | None = None, world=None):
    """The drawn stroke at path as a trajectory; world (optional): the world it will run in."""
    path = Path(path)
    if not path.exists():
        raise TrajectoryError(f"{path}: no such trajectory file (or built-in name: line, ellipse, figure8)")
    if path.suffix.lower() == ".json":
        points, units, scale = _read_json(path)
    elif path.suffix.lower() == ".csv":
        points, units, scale = _read_csv(path)
    else:
        raise TrajectoryError(f"{path}: a drawn trajectory is a .csv or .json file")
    if len(points) < MIN_POINTS:
        raise TrajectoryError(f"{path}: {len(points)} points; a drawn trajectory needs at least {MIN_POINTS}")
    if len(points) > MAX_POINTS:
        raise TrajectoryError(f"{path}: {len(points)} points is more than {MAX_POINTS}")
    if units == "px":
        if scale is None or not scale > 0:
            raise TrajectoryError(f"{path}: pixel points need a positive scale_m_per_px")
        x0, y0 = points[0]
        points = [((x - x0) * scale, -(y - y0) * scale) for x, y in points]  # screen y grows downwards
    else:
        x0, y0 = points[0]
        points = [(x - x0, y - y0) for x, y in points]
    speed = robot.limits.max_speed_m_s if speed_m_s is None else speed_m_s
    if not 0 < speed <= robot.limits.max_speed_m_s:
        raise TrajectoryError(f"{path}: speed {speed:g} m/s is beyond the robot's limit {robot.limits.max_speed_m_s:g} m/s")
    length = _check_reach(path, points, robot, world)
    if length < 2 * RESAMPLE_M:
        raise TrajectoryError(f"{path}: the stroke is only {100 * length:.1f} cm long")
    return from_path(path.stem, smooth(resample(points, RESAMPLE_M)), speed, robot.limits.max_accel_m_s2 / 2)
