"""GET /v1/maps/{map_id}/roadmap: the latest roadmap, pre-encoded; ETag / If-None-Match give 304."""
from __future__ import annotations

from fastapi import APIRouter, Depends, Request, Response
from fastapi.responses import JSONResponse

from host.cloud.service.schemas import RoadmapMessageSchema
from host.cloud.service.state import ServiceState, known_map, service_state

router = APIRouter(prefix="/v1/maps", tags=["roadmaps"])


@router.get("/{map_id}/roadmap", response_model=RoadmapMessageSchema,
            responses={304: {"description": "the roadmap named in If-None-Match is still the latest"},
                       503: {"description": "no roadmap yet (being computed); retry after the Retry-After seconds"}})
async def get_roadmap(map_id: str, request: Request, state: ServiceState = Depends(service_state)):
    record = known_map(state, map_id)
    roadmap = record.roadmap
    if roadmap is None:
        detail = record.last_error or f"the roadmap of map {map_id!r} version {record.version} is being computed"
        return JSONResponse({"detail": detail}, 503, {"retry-after": "1"})
    headers = {"etag": roadmap.etag, "x-map-version": str(record.version)}
    if request.headers.get("if-none-match") == roadmap.etag:
        return Response(status_code=304, headers=headers)
    if "gzip" in request.headers.get("accept-encoding", ""):
        headers |= {"content-encoding": "gzip", "vary": "accept-encoding"}
        return Response(roadmap.payload_gzip, 200, headers, media_type="application/json")
    return Response(roadmap.payload, 200, headers, media_type="application/json")

