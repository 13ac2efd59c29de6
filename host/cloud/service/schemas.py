"""Request and response bodies of the service's API, as pydantic models (they make the OpenAPI schema)."""
from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationInfo

from host.cloud.service.limits import MAX_COORD_M, MAX_NODES, MAX_REPORT_ITEMS, LimitError, check_json_tree


def _robot_radius_m() -> float:
    from host.robot import load_robot

    return load_robot().body.radius_m


Coordinate = Field(ge=-MAX_COORD_M, le=MAX_COORD_M)


def _json_tree(value: dict, info: ValidationInfo) -> dict:
    try:
        check_json_tree(value, info.field_name or "")
    except LimitError as exc:  # pydantic makes a ValueError a 422 naming the field
        raise ValueError(str(exc)) from None
    return value


# A free-form table (a world, a robot, a controller): every number finite and of bounded size, bounded depth,
# checked before any code that does arithmetic on it sees it.
JsonTable = Annotated[dict[str, Any], AfterValidator(_json_tree)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Planning(Strict):
    kind: Literal["prm", "prm_star", "lazy_prm"] = "prm"
    node_count: int = Field(1000, ge=10, le=MAX_NODES)
    neighbours: int | None = Field(None, ge=2, le=30, description="k of k-nearest (prm, lazy_prm; default 20 and 10); "
                                                                  "prm_star picks its own")
    robot_radius_m: float = Field(default_factory=_robot_radius_m, ge=0.05, le=2.0)
    margin_m: float = Field(0.05, ge=0.0, le=0.5)
    seed: int = Field(0, ge=0, le=2**31 - 1)
    boundary_fraction: float = Field(0.3, ge=0.0, le=0.9)


class MapUpload(Strict):
    world: JsonTable = Field(description="a world with the structure of scenarios/*.toml, as JSON; bounds "
                                              "are required")
    planning: Planning = Field(default_factory=Planning)


class RoadmapInfo(BaseModel):
    version: str
    map_version: int
    generation: int
    node_count: int
    edge_count: int
    bytes: int
    gzip_bytes: int
    build_s: float


class MapInfo(BaseModel):
    map_id: str
    map_version: int
    generation: int
    reported_obstacles: int
    computing: bool
    roadmap: RoadmapInfo | None
    last_error: str | None


class MapDetail(MapInfo):
    world: dict[str, Any]
    planning: dict[str, Any]


class CircleReport(Strict):
    x_m: float = Coordinate
    y_m: float = Coordinate
    radius_m: float = Field(ge=0.01, le=2.0)


class SegmentReport(Strict):
    x1_m: float = Coordinate
    y1_m: float = Coordinate
    x2_m: float = Coordinate
    y2_m: float = Coordinate


class ObstacleReport(Strict):
    circles: list[CircleReport] = Field(default_factory=list, max_length=MAX_REPORT_ITEMS)
    segments: list[SegmentReport] = Field(default_factory=list, max_length=MAX_REPORT_ITEMS)


class ObstacleAck(BaseModel):
    map_id: str
    map_version: int
    added: int
    skipped: int


class Health(BaseModel):
    status: Literal["ok"]
    maps: int
    precomputes_running: int
    precomputes_pending: int
    roadmaps_completed: int


class RoadmapMessageSchema(BaseModel):
    """Documentation of GET /v1/maps/{map_id}/roadmap's body (served pre-encoded)."""

    format: Literal["kiwi-roadmap/1"]
    map_id: str
    map_version: int
    generation: int
    version: str = Field(description="map_version.generation")
    kind: str
    robot_radius_m: float
    clearance_m: float = Field(description="robot radius plus margin: what every edge keeps clear")
    edges_checked: bool = Field(description="false for lazy_prm: the robot checks the edges it uses")
    node_count: int
    edge_count: int
    edge_index_bytes: Literal[2, 4]
    nodes_f32le: str = Field(description="base64 of node_count x (x_m, y_m) little-endian float32")
    edges_le: str = Field(description="base64 of edge_count x (i, j), i < j, little-endian uint16 or uint32")
    build_s: float
    world: dict[str, Any]
