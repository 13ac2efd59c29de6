"""GET /v1/health: is the service up, how many maps, how busy the precomputer is."""
from __future__ import annotations

from fastapi import APIRouter, Depends

from host.cloud.service.schemas import Health
from host.cloud.service.state import ServiceState, service_state

router = APIRouter(prefix="/v1", tags=["service"])


@router.get("/health", response_model=Health)
async def health(state: ServiceState = Depends(service_state)) -> Health:
    p = state.precomputer
    return Health(status="ok", maps=len(state.store.maps), precomputes_running=p.running if p else 0,
                  precomputes_pending=len(p.pending) if p else 0, roadmaps_completed=p.completed if p else 0)
