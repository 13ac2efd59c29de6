"""What the service accepts: map sizes, obstacle counts, coordinates, roadmap sizes; one-line reasons otherwise."""
from __future__ import annotations

import math

from host.world.load import World, WorldError, world_from_dict

MAX_COORD_M = 10_000.0
MAX_AREA_M2 = 1.0e6
MAX_OBSTACLES = 2_000          # circles + polygons + walls, uploaded and reported together
MAX_POLYGON_POINTS = 64
MAX_TEXT_CHARS = 200
MAX_NODES = 5_000
MAX_REPORT_ITEMS = 100
MAP_ID_PATTERN = r"^[A-Za-z0-9_-]{1,64}$"
# Free-form JSON tables (worlds, robots, controllers): no quantity in them comes near 1e9 (the largest is a
# baud rate), and beyond 2^53 an integer is not even exact as a float; Python's json reads a 400-digit
# integer happily, and float() of it raises OverflowError in whatever code touches it first.
MAX_JSON_NUMBER = 1.0e9
MAX_JSON_DEPTH = 16            # a world is 4 deep (polygon.points[i][j]); a robot or controller 3


class LimitError(ValueError):
    """A request beyond the service's limits; the message is one line."""


def _number_text(value) -> str:
    text = repr(value)
    return text if len(text) <= 24 else f"{text[:12]}...({len(text)} characters)"


def check_json_tree(tree, root: str = "") -> None:
    """Every number finite and within +-MAX_JSON_NUMBER, nesting at most MAX_JSON_DEPTH, keys strings.

    Iterative, so a deep tree cannot exhaust the stack here; ints are compared exactly (never converted).
    """
    stack = [(tree, root, 0)]
    while stack:
        value, where, depth = stack.pop()
        if depth > MAX_JSON_DEPTH:
            raise LimitError(f"{where or 'value'} is nested deeper than {MAX_JSON_DEPTH} levels")
        if isinstance(value, dict):
            for key, item in value.items():
                if not isinstance(key, str):
                    raise LimitError(f"{where or 'value'} has a key that is not a string")
                stack.append((item, f"{where}.{key}" if where else key, depth + 1))
        elif isinstance(value, list):
            stack.extend((item, f"{where}[{i}]", depth + 1) for i, item in enumerate(value))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            if isinstance(value, float) and not math.isfinite(value):
                raise LimitError(f"{where} = {value!r} must be a finite number")
            if abs(value) > MAX_JSON_NUMBER:
                raise LimitError(f"{where} = {_number_text(value)} is beyond +-{MAX_JSON_NUMBER:g}")


def _coords(value, where: str):
    """Every number in a (nested) list or table: finite and within +-MAX_COORD_M."""
    if isinstance(value, dict):
        for key, item in value.items():
            _coords(item, f"{where}.{key}" if where else key)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _coords(item, f"{where}[{i}]")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        # int against float compares exactly in Python; math.isfinite(int) would overflow beyond 1e308.
        if (isinstance(value, float) and not math.isfinite(value)) or abs(value) > MAX_COORD_M:
            raise LimitError(f"world.{where} = {_number_text(value)} must be finite and within +-{MAX_COORD_M:g} m")


def check_world(world_dict: dict, map_id: str) -> World:
    """Limits first (cheap, bounded), then the emulator's own rules (host.world.load.world_from_dict)."""
    if not isinstance(world_dict, dict):
        raise LimitError("world must be a JSON object with the scenario TOML's structure")
    check_json_tree(world_dict, "world")
    for key in ("circle", "polygon", "wall"):
        if key in world_dict and not isinstance(world_dict[key], list):
            raise LimitError(f"world.{key} must be a list")
    count = sum(len(world_dict.get(k, [])) for k in ("circle", "polygon", "wall"))
    if count > MAX_OBSTACLES:
        raise LimitError(f"world has {count} obstacles, at most {MAX_OBSTACLES} are accepted")
    for i, polygon in enumerate(world_dict.get("polygon", [])):
        points = polygon.get("points") if isinstance(polygon, dict) else None
        if isinstance(points, list) and len(points) > MAX_POLYGON_POINTS:
            raise LimitError(f"world.polygon[{i}] has {len(points)} points, at most {MAX_POLYGON_POINTS}")
    for key in ("name", "description"):
        if isinstance(world_dict.get(key), str) and len(world_dict[key]) > MAX_TEXT_CHARS:
            raise LimitError(f"world.{key} is longer than {MAX_TEXT_CHARS} characters")
    _coords(world_dict, "")
    try:
        world = world_from_dict(world_dict, f"map {map_id}")
    except WorldError as exc:
        raise LimitError(str(exc)) from None
    if world.bounds is None:
        raise LimitError(f"map {map_id}: bounds are required (the roadmap samples inside them)")
    b = world.bounds
    if (b.x_max_m - b.x_min_m) * (b.y_max_m - b.y_min_m) > MAX_AREA_M2:
        raise LimitError(f"map {map_id}: the bounds cover more than {MAX_AREA_M2:g} m^2")
    return world
