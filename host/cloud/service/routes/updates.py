"""WebSocket /v1/maps/{map_id}/updates: a notice each time the map gets a new roadmap (the current one first)."""
from __future__ import annotations

import asyncio

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from host.cloud.service.precompute import notice_of
from host.cloud.service.store import valid_map_id

router = APIRouter(prefix="/v1/maps", tags=["roadmaps"])


@router.websocket("/{map_id}/updates")
async def updates(websocket: WebSocket, map_id: str):
    state = websocket.app.state.kiwi
    if not valid_map_id(map_id) or map_id not in state.store.maps:
        await websocket.accept()  # then the close code reaches the client (before it, the handshake gets 403)
        await websocket.close(code=1008, reason=f"no map {map_id[:64]!r}")
        return
    await websocket.accept()
    queue = state.precomputer.subscribe(map_id)
    try:
        record = state.store.maps.get(map_id)
        if record is not None and record.roadmap is not None:
            await websocket.send_json(notice_of(map_id, record.roadmap))
        # Whatever the client sends is ignored; reading it is how a closed connection is noticed.
        reader = asyncio.create_task(_drain(websocket))
        while not reader.done():
            getter = asyncio.create_task(queue.get())
            done, _ = await asyncio.wait({getter, reader}, return_when=asyncio.FIRST_COMPLETED)
            if getter in done:
                await websocket.send_json(getter.result())
            else:
                getter.cancel()
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        state.precomputer.unsubscribe(map_id, queue)


async def _drain(websocket: WebSocket) -> None:
    try:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return
    except (WebSocketDisconnect, RuntimeError):
        return
