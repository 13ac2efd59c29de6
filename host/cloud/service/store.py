"""The service's maps: versioned worlds, their latest roadmaps, obstacle merging, optional persistence."""
from __future__ import annotations

import copy
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from host.cloud.service.limits import MAX_OBSTACLES, LimitError, check_world

# A reported circle within this distance of being inside a known one is the same obstacle seen again.
_SAME_OBSTACLE_M = 0.05


class StateError(ValueError):
    """The state directory cannot be used or holds a file that is not a map; one line."""


@dataclass
class RoadmapRecord:
    generation: int
    map_version: int
    payload: bytes               # the encoded message, served as is
    payload_gzip: bytes          # the same, gzip-compressed, for clients that accept it
    node_count: int
    edge_count: int
    build_s: float

    @property
    def etag(self) -> str:
        return f'"{self.map_version}.{self.generation}"'


@dataclass
class MapRecord:
    map_id: str
    version: int
    world: dict                  # the uploaded world plus merged reports, scenario-TOML structure
    planning: dict
    generation: int = 0          # roadmaps made for this map so far, over all its versions
    reported: int = 0            # obstacles merged from robots' reports
    roadmap: RoadmapRecord | None = None
    last_error: str | None = None
    computing: bool = False


def _obstacle_count(world: dict) -> int:
    return sum(len(world.get(k, [])) for k in ("circle", "polygon", "wall"))


@dataclass
class MapStore:
    max_maps: int
    state_dir: Path | None = None
    maps: dict[str, MapRecord] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.state_dir is None:
            return
        try:
            self.state_dir.mkdir(parents=True, exist_ok=True)
            for path in self.state_dir.glob("*.tmp"):  # a write cut short before its rename: never the truth
                path.unlink()
        except OSError as exc:
            raise StateError(f"state directory {self.state_dir}: {exc.strerror or exc}") from None
        for path in sorted(self.state_dir.glob("*.json")):
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
                record = MapRecord(data["map_id"], data["version"], data["world"], data["planning"],
                                   data["generation"], data.get("reported", 0))
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise StateError(f"state directory: {path} is not a map this service wrote "
                                 f"({type(exc).__name__}: {exc})"[:300]) from None
            self.maps[record.map_id] = record

    def _save(self, record: MapRecord) -> None:
        if self.state_dir is None:
            return
        data = {"map_id": record.map_id, "version": record.version, "world": record.world,
                "planning": record.planning, "generation": record.generation, "reported": record.reported}
        target = self.state_dir / f"{record.map_id}.json"
        tmp = target.with_suffix(".tmp")
        with open(tmp, "w", encoding="utf-8") as file:
            file.write(json.dumps(data))
            file.flush()
            os.fsync(file.fileno())  # on disk before the rename, so a power cut cannot leave an empty map file
        os.replace(tmp, target)  # atomic: a crash leaves the old or the new file, never half of one

    def put(self, map_id: str, world: dict, planning: dict) -> tuple[MapRecord, bool]:
        """Creates or replaces a map (version + 1); returns the record and whether it is new."""
        check_world(world, map_id)
        record = self.maps.get(map_id)
        if record is None:
            if len(self.maps) >= self.max_maps:
                raise LimitError(f"the service holds {self.max_maps} maps already; delete one first")
            record = MapRecord(map_id, 1, world, planning)
            self.maps[map_id] = record
            created = True
        else:
            record.version += 1
            record.world, record.planning, record.reported = world, planning, 0
            created = False
        self._save(record)
        return record, created

    def delete(self, map_id: str) -> bool:
        if self.maps.pop(map_id, None) is None:
            return False
        if self.state_dir is not None:
            (self.state_dir / f"{map_id}.json").unlink(missing_ok=True)
        return True

    def store_roadmap(self, map_id: str, roadmap: RoadmapRecord) -> bool:
        """Keeps a finished roadmap if it was made for the map's current version."""
        record = self.maps.get(map_id)
        if record is None or roadmap.map_version != record.version:
            return False
        record.roadmap = roadmap
        self._save(record)
        return True

    def next_generation(self, map_id: str) -> int:
        record = self.maps[map_id]
        record.generation += 1
        return record.generation

    def merge_obstacles(self, map_id: str, circles: list[dict], walls: list[dict]) -> tuple[MapRecord, int, int]:
        """Adds reported obstacles not already known; bumps the version if any was added.

        Returns (record, added, skipped). An obstacle is skipped when it repeats a known one, would
        make the map invalid (e.g. cover its start) or would exceed the obstacle limit.
        """
        record = self.maps[map_id]
        world = copy.deepcopy(record.world)
        added = skipped = 0
        for key, items in (("circle", circles), ("wall", walls)):
            for item in items:
                if _obstacle_count(world) >= MAX_OBSTACLES or self._known(world, key, item):
                    skipped += 1
                    continue
                trial = copy.deepcopy(world)
                trial.setdefault(key, []).append(item)
                try:
                    check_world(trial, map_id)
                except LimitError:
                    skipped += 1
                    continue
                world, added = trial, added + 1
        if added:
            record.world, record.version, record.reported = world, record.version + 1, record.reported + added
            self._save(record)
        return record, added, skipped

    @staticmethod
    def _known(world: dict, key: str, item: dict) -> bool:
        if key == "circle":
            return any(math.hypot(item["x_m"] - c["x_m"], item["y_m"] - c["y_m"]) + item["radius_m"]
                       <= c["radius_m"] + _SAME_OBSTACLE_M for c in world.get("circle", []))
        ends = ((item["x1_m"], item["y1_m"]), (item["x2_m"], item["y2_m"]))
        for w in world.get("wall", []):
            known = ((w["x1_m"], w["y1_m"]), (w["x2_m"], w["y2_m"]))
            if all(min(math.dist(e, k) for k in known) <= _SAME_OBSTACLE_M for e in ends):
                return True
        return False


def valid_map_id(map_id: str) -> bool:
    from host.cloud.service.limits import MAP_ID_PATTERN

    return re.fullmatch(MAP_ID_PATTERN, map_id) is not None
