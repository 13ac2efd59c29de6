"""What the cloud client hands the control loop: immutable plans and status snapshots."""
from __future__ import annotations

from dataclasses import dataclass

FRESH, STALE, NO_PLAN = "fresh", "stale", "no_plan"


@dataclass(frozen=True)
class Plan:
    """A path from start to goal on the robot's latest roadmap (ok False: why not, e.g. "no_path")."""

    ok: bool
    waypoints: tuple[tuple[float, float], ...]
    length_m: float
    start: tuple[float, float]
    goal: tuple[float, float]
    roadmap_version: str
    reason: str
    query_ms: float
    computed_at_s: float       # time.monotonic() when it was made
    request_id: int = 0        # the latest replan() it answers: made after that call, with every report before it


@dataclass(frozen=True)
class ClientStatus:
    state: str                 # fresh: the service confirmed the roadmap lately; stale: it did not; no_plan
    connected: bool
    roadmap_version: str | None
    map_version: int | None
    contact_age_s: float | None
    backoff_s: float
    reports_pending: int
    edges_alive: int | None
    counters: dict


@dataclass(frozen=True)
class LocalObstacle:
    """An obstacle the robot found, numbered so the service's acknowledgement can be matched to it."""

    ident: int
    kind: str                  # "circle": (x_m, y_m, radius_m); "segment": (x1_m, y1_m, x2_m, y2_m)
    values: tuple[float, ...]
