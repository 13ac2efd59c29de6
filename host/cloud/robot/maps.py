"""The robot's map on the service: use the one the service holds, or upload the robot's own world when it has none."""
from __future__ import annotations

import re
import urllib.parse
from pathlib import Path

import httpx

MAP_ID = re.compile(r"[A-Za-z0-9_-]{1,64}")


class MapError(RuntimeError):
    """The map cannot be used or uploaded; one line."""

    unreachable = False


class Unreachable(MapError):
    unreachable = True


def local_world(world: str) -> dict:
    from host.textfile import load_toml

    return load_toml(world_file(world), f"the world {world}", MapError)


def world_file(spec: str) -> Path:
    from host.world.load import scenario_path

    path = Path(spec)
    return path if path.suffix == ".toml" or path.exists() else scenario_path(spec)


def world_of_port(port: str) -> str | None:
    """The world an emu:// port emulates (its name or file), else None."""
    parts = urllib.parse.urlsplit(port)
    if parts.scheme != "emu":
        return None
    return (parts.netloc + parts.path if parts.netloc else parts.path).rstrip("/") or "empty"


def parse_map(spec: str | None, port: str) -> tuple[str, str | None]:
    """--map ID, --map ID=WORLD or nothing (an emu:// port's world) -> (map id, world to upload if missing)."""
    if spec:
        map_id, _, world = spec.partition("=")
        world = world or None
    else:
        world = world_of_port(port)
        if world is None:
            raise MapError("--cloud with a robot's port needs --map ID (or --map ID=WORLD to upload WORLD)")
        map_id = Path(world).stem
    if not MAP_ID.fullmatch(map_id):
        raise MapError(f"map id {map_id!r} must be 1-64 letters, digits, '_' or '-'")
    return map_id, world


def ensure_map(url: str, token: str | None, map_id: str, world: str | None, planning: dict,
               timeout_s: float = 10.0) -> tuple[dict, str]:
    """The map's world as the service holds it (with merged reports) and 'service' or 'uploaded'."""
    headers = {"authorization": f"Bearer {token}"} if token else {}
    with httpx.Client(base_url=url.rstrip("/"), headers=headers, timeout=timeout_s) as http:
        try:
            got = http.get(f"/v1/maps/{map_id}")
            if got.status_code == 200:
                return got.json()["world"], "service"
            if got.status_code != 404:
                raise MapError(f"GET /v1/maps/{map_id}: HTTP {got.status_code}: {got.text[:160]}")
            if world is None:
                raise MapError(f"the service has no map {map_id!r} and there is no world to upload (--map ID=WORLD)")
            world_dict = local_world(world)
            put = http.put(f"/v1/maps/{map_id}", json={"world": world_dict, "planning": planning})
            if put.status_code not in (200, 201):
                raise MapError(f"PUT /v1/maps/{map_id}: HTTP {put.status_code}: {put.text[:160]}")
            return world_dict, "uploaded"
        except httpx.HTTPError as exc:
            raise Unreachable(f"the service at {url} does not answer: {type(exc).__name__}: {exc}") from None
