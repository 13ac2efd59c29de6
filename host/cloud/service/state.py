"""What every route module shares: the config, the map store and the precomputer (also for future services)."""
from __future__ import annotations

from dataclasses import dataclass, field

from fastapi import HTTPException, Request

from host.cloud.service.config import ServiceConfig
from host.cloud.service.precompute import Precomputer
from host.cloud.service.store import MapRecord, MapStore, valid_map_id


@dataclass
class ServiceState:
    config: ServiceConfig
    store: MapStore
    precomputer: Precomputer | None = None
    services: dict = field(default_factory=dict)  # what route modules start in their on_startup(state) hooks


def service_state(request: Request) -> ServiceState:
    return request.app.state.kiwi


def known_map(state: ServiceState, map_id: str) -> MapRecord:
    """The map or a 404 (the id's pattern is checked first: a 422 for ids that can never exist)."""
    if not valid_map_id(map_id):
        raise HTTPException(422, f"map id {map_id[:80]!r} must be 1-64 letters, digits, '_' or '-'")
    record = state.store.maps.get(map_id)
    if record is None:
        raise HTTPException(404, f"no map {map_id!r}")
    return record
