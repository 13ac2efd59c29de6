"""Maps: upload (PUT), list, read, delete, and robots' obstacle reports merged into the map."""
from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException, Response

from host.cloud.service.limits import LimitError
from host.cloud.service.schemas import MapDetail, MapInfo, MapUpload, ObstacleAck, ObstacleReport, RoadmapInfo
from host.cloud.service.state import ServiceState, known_map, service_state
from host.cloud.service.store import MapRecord, valid_map_id

router = APIRouter(prefix="/v1/maps", tags=["maps"])


def map_info(record: MapRecord) -> dict:
    r = record.roadmap
    roadmap = None if r is None else RoadmapInfo(
        version=f"{r.map_version}.{r.generation}", map_version=r.map_version, generation=r.generation,
        node_count=r.node_count, edge_count=r.edge_count, bytes=len(r.payload), gzip_bytes=len(r.payload_gzip), build_s=r.build_s)
    return dict(map_id=record.map_id, map_version=record.version, generation=record.generation,
                reported_obstacles=record.reported, computing=record.computing, roadmap=roadmap,
                last_error=record.last_error)


@router.get("", response_model=list[MapInfo])
async def list_maps(state: ServiceState = Depends(service_state)):
    return [MapInfo(**map_info(r)) for r in state.store.maps.values()]


@router.put("/{map_id}", response_model=MapInfo, status_code=200,
            responses={201: {"model": MapInfo, "description": "a new map"}})
async def put_map(map_id: str, upload: MapUpload, response: Response, state: ServiceState = Depends(service_state)):
    """Creates or replaces a map (its version goes up by one); its roadmap is computed in the background."""
    if not valid_map_id(map_id):
        raise HTTPException(422, f"map id {map_id[:80]!r} must be 1-64 letters, digits, '_' or '-'")
    try:
        record, created = state.store.put(map_id, upload.world, upload.planning.model_dump())
    except LimitError as exc:
        raise HTTPException(422 if "maps already" not in str(exc) else 409, str(exc)) from None
    state.precomputer.request(map_id)
    response.status_code = 201 if created else 200
    return MapInfo(**map_info(record))


@router.get("/{map_id}", response_model=MapDetail)
async def get_map(map_id: str, state: ServiceState = Depends(service_state)):
    record = known_map(state, map_id)
    return MapDetail(**map_info(record), world=record.world, planning=record.planning)


@router.delete("/{map_id}", status_code=204)
async def delete_map(map_id: str, state: ServiceState = Depends(service_state)):
    known_map(state, map_id)
    state.store.delete(map_id)
    return Response(status_code=204)


@router.post("/{map_id}/obstacles", response_model=ObstacleAck)
async def report_obstacles(map_id: str, report: ObstacleReport, state: ServiceState = Depends(service_state)):
    """Obstacles a robot found: new ones join the map, whose version goes up and roadmap is recomputed."""
    known_map(state, map_id)
    walls = [{"x1_m": s.x1_m, "y1_m": s.y1_m, "x2_m": s.x2_m, "y2_m": s.y2_m} for s in report.segments
             if (s.x1_m, s.y1_m) != (s.x2_m, s.y2_m)]
    record, added, skipped = state.store.merge_obstacles(map_id, [c.model_dump() for c in report.circles], walls)
    skipped += len(report.segments) - len(walls)
    if added:
        state.precomputer.request(map_id)
    return ObstacleAck(map_id=map_id, map_version=record.version, added=added, skipped=skipped)
