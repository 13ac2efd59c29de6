"""Worlds: TOML files in scenarios/, loaded and validated into frozen dataclasses (host/world/types.py)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from host.world.geometry import first_self_crossing, signed_area
from host.world.types import Bounds, Circle, Polygon, Pose, Track, Wall, World

__all__ = ["Bounds", "Circle", "Polygon", "Pose", "Track", "Wall", "World", "WorldError",
           "SCENARIO_DIR", "load_world", "scenario_names", "scenario_path", "world_from_dict"]

ROOT = Path(__file__).resolve().parents[2]
SCENARIO_DIR = ROOT / "scenarios"

_TOP_KEYS = {"name", "description", "bounds", "start", "goal", "track", "circle", "polygon", "wall"}


class WorldError(ValueError):
    """A world file that cannot be used; the message is one line naming the file and the key."""


def _show(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace('"', '\\"') + '"'
    return repr(value)


class _Checker:
    """Typed access to a parsed TOML table that raises WorldError naming source and key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, message: str) -> WorldError:
        return WorldError(f"{self.source}: {message}")

    def table(self, data: Any, where: str, required: set[str], optional: set[str]) -> dict:
        if not isinstance(data, dict):
            raise self.fail(f"{where} must be a table, not {_show(data)}")
        for key in data:
            if key not in required and key not in optional:
                known = ", ".join(sorted(required | optional))
                raise self.fail(f"{where + '.' if where else ''}{key} is not a known key (known: {known})")
        for key in sorted(required):
            if key not in data:
                raise self.fail(f"{where + '.' if where else ''}{key} is missing")
        return data

    def tables(self, data: dict, key: str) -> list[tuple[str, dict]]:
        items = data.get(key, [])
        if not isinstance(items, list):
            raise self.fail(f"{key} must be an array of tables ([[{key}]])")
        return [(f"{key}[{i}]", item) for i, item in enumerate(items)]

    def number(self, data: dict, where: str, key: str, default: float | None = None) -> float:
        if key not in data and default is not None:
            return default
        return self.finite(data[key], f"{where}.{key}")

    def finite(self, value: Any, name: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(f"{name} = {_show(value)} must be a number")
        if not math.isfinite(value):
            raise self.fail(f"{name} = {_show(value)} must be finite")
        return float(value)

    def point(self, value: Any, name: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(f"{name} = {_show(value)} must be a point [x, y]")
        return (self.finite(value[0], f"{name}[0]"), self.finite(value[1], f"{name}[1]"))

    def text(self, data: dict, key: str) -> str:
        value = data[key]
        if not isinstance(value, str) or not value.strip():
            raise self.fail(f"{key} = {_show(value)} must be a non-empty string")
        return value


def _pose(chk: _Checker, data: Any, where: str) -> Pose:
    table = chk.table(data, where, {"x_m", "y_m"}, {"heading_deg"})
    return Pose(chk.number(table, where, "x_m"), chk.number(table, where, "y_m"),
                chk.number(table, where, "heading_deg", 0.0))


def _bounds(chk: _Checker, data: Any) -> Bounds:
    t = chk.table(data, "bounds", {"x_min_m", "x_max_m", "y_min_m", "y_max_m"}, {"walls_at_bounds"})
    walls = t.get("walls_at_bounds", False)
    if not isinstance(walls, bool):
        raise chk.fail(f"bounds.walls_at_bounds = {_show(walls)} must be true or false")
    b = Bounds(*(chk.number(t, "bounds", k) for k in ("x_min_m", "x_max_m", "y_min_m", "y_max_m")), walls)
    if b.x_max_m <= b.x_min_m:
        raise chk.fail(f"bounds.x_max_m = {b.x_max_m!r} must be > x_min_m = {b.x_min_m!r}")
    if b.y_max_m <= b.y_min_m:
        raise chk.fail(f"bounds.y_max_m = {b.y_max_m!r} must be > y_min_m = {b.y_min_m!r}")
    return b


def _circle(chk: _Checker, where: str, data: Any) -> Circle:
    t = chk.table(data, where, {"x_m", "y_m", "radius_m"}, set())
    c = Circle(chk.number(t, where, "x_m"), chk.number(t, where, "y_m"), chk.number(t, where, "radius_m"))
    if c.radius_m <= 0.0:
        raise chk.fail(f"{where}.radius_m = {c.radius_m!r} must be > 0")
    return c


def _polygon(chk: _Checker, where: str, data: Any) -> Polygon:
    t = chk.table(data, where, {"points"}, set())
    raw = t["points"]
    if not isinstance(raw, list):
        raise chk.fail(f"{where}.points = {_show(raw)} must be a list of [x, y] points")
    if len(raw) < 3:
        raise chk.fail(f"{where}.points has {len(raw)} points, needs at least 3")
    points = tuple(chk.point(p, f"{where}.points[{i}]") for i, p in enumerate(raw))
    area = signed_area(points)
    if area == 0.0:
        raise chk.fail(f"{where}.points enclose no area")
    crossing = first_self_crossing(points)
    if crossing is not None:
        raise chk.fail(f"{where}.points: edges {crossing[0]} and {crossing[1]} meet; the polygon must be simple")
    return Polygon(points if area > 0.0 else points[::-1])


def _wall(chk: _Checker, where: str, data: Any) -> Wall:
    t = chk.table(data, where, {"x1_m", "y1_m", "x2_m", "y2_m"}, set())
    w = Wall(*(chk.number(t, where, k) for k in ("x1_m", "y1_m", "x2_m", "y2_m")))
    if (w.x1_m, w.y1_m) == (w.x2_m, w.y2_m):
        raise chk.fail(f"{where}: its two ends are the same point")
    return w


def _track(chk: _Checker, data: Any) -> Track:
    t = chk.table(data, "track", {"from", "to"}, set())
    track = Track(chk.point(t["from"], "track.from"), chk.point(t["to"], "track.to"))
    if track.length_m == 0.0:
        raise chk.fail("track.to must differ from track.from")
    return track


def world_from_dict(data: dict, source: str = "<memory>") -> World:
    """Validate a parsed world (the TOML file's dict) and build the World."""
    chk = _Checker(source)
    chk.table(data, "", {"name", "description", "start"}, _TOP_KEYS)
    world = World(
        name=chk.text(data, "name"),
        description=chk.text(data, "description"),
        start=_pose(chk, data["start"], "start"),
        source=source,
        goal=_pose(chk, data["goal"], "goal") if "goal" in data else None,
        bounds=_bounds(chk, data["bounds"]) if "bounds" in data else None,
        track=_track(chk, data["track"]) if "track" in data else None,
        circles=tuple(_circle(chk, w, d) for w, d in chk.tables(data, "circle")),
        polygons=tuple(_polygon(chk, w, d) for w, d in chk.tables(data, "polygon")),
        walls=tuple(_wall(chk, w, d) for w, d in chk.tables(data, "wall")),
    )
    for key, pose in (("start", world.start), ("goal", world.goal)):
        if pose is None:
            continue
        if world.bounds is not None and not world.bounds.contains(pose.x_m, pose.y_m):
            raise chk.fail(f"{key} = ({pose.x_m!r}, {pose.y_m!r}) is outside the bounds")
        if world.clearance(pose.x_m, pose.y_m) < 0.0:
            raise chk.fail(f"{key} = ({pose.x_m!r}, {pose.y_m!r}) is inside an obstacle")
    return world


def _display(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def load_world(path: str | Path) -> World:
    """Load and validate a world file; every problem raises a one-line WorldError."""
    from host.textfile import load_toml

    path = Path(path)
    source = _display(path)
    return world_from_dict(load_toml(path, source, WorldError), source)


def scenario_names() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def scenario_path(name: str) -> Path:
    """"two_obstacles" -> scenarios/two_obstacles.toml; a path (with / or .toml) is taken as is."""
    if "/" in name or "\\" in name or name.endswith(".toml"):
        return Path(name)
    path = SCENARIO_DIR / f"{name}.toml"
    if not path.is_file():
        raise WorldError(f"scenarios/{name}.toml: no such scenario (known: {', '.join(scenario_names())})")
    return path
