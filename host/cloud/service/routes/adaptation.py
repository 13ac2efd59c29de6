"""/v1/adapt/{session}: the adaptive law's slow updates, batch least squares on the telemetry robots stream."""
from __future__ import annotations

import asyncio
import re
import time

from fastapi import APIRouter, Depends, HTTPException, Response

from host.cloud.service import gains_math
from host.cloud.service.adapt_session import AdaptSession, BatchError
from host.cloud.service.control_schemas import AdaptAnswer, AdaptSessionCreate, TelemetryBatch
from host.cloud.service.state import ServiceState, service_state

router = APIRouter(prefix="/v1/adapt", tags=["controller"])

MAX_SESSIONS = 64
IDLE_S = 3600.0          # a session not heard from for this long makes room for a new one
SESSION_PATTERN = r"[A-Za-z0-9_-]{1,64}"


class Sessions:
    def __init__(self):
        self.sessions: dict[str, AdaptSession] = {}
        self.locks: dict[str, asyncio.Lock] = {}

    def evict_idle(self) -> None:
        now = time.monotonic()
        for sid in [s for s, v in self.sessions.items() if now - v.touched > IDLE_S]:
            self.sessions.pop(sid, None)
            self.locks.pop(sid, None)


def on_startup(state: ServiceState) -> None:
    state.services["adapt"] = Sessions()


def _sessions(state: ServiceState) -> Sessions:
    return state.services["adapt"]


def _known(state: ServiceState, session: str) -> AdaptSession:
    if not re.fullmatch(SESSION_PATTERN, session):
        raise HTTPException(422, f"session id {session[:80]!r} must be 1-64 letters, digits, '_' or '-'")
    record = _sessions(state).sessions.get(session)
    if record is None:
        raise HTTPException(404, f"no adaptation session {session!r} (create it with PUT)")
    return record


@router.put("/{session}", response_model=AdaptAnswer, status_code=200,
            responses={201: {"model": AdaptAnswer, "description": "a new session"}})
async def create(session: str, body: AdaptSessionCreate, response: Response,
                 state: ServiceState = Depends(service_state)):
    """Starts (or restarts) a session: the estimates begin at the robot's nominal model."""
    if not re.fullmatch(SESSION_PATTERN, session):
        raise HTTPException(422, f"session id {session[:80]!r} must be 1-64 letters, digits, '_' or '-'")
    try:
        robot, cfg = gains_math.validated(body.robot, body.controller)
    except gains_math.GainsInputError as exc:
        raise HTTPException(422, str(exc)) from None
    store = _sessions(state)
    store.evict_idle()
    existed = session in store.sessions
    if not existed and len(store.sessions) >= MAX_SESSIONS:
        raise HTTPException(409, f"the service holds {MAX_SESSIONS} adaptation sessions already")
    store.sessions[session] = AdaptSession(session, robot, cfg, body.forget_s)
    store.locks.setdefault(session, asyncio.Lock())
    response.status_code = 200 if existed else 201
    return AdaptAnswer(**store.sessions[session].answer())


@router.post("/{session}", response_model=AdaptAnswer)
async def telemetry(session: str, batch: TelemetryBatch, state: ServiceState = Depends(service_state)):
    """A batch of consecutive samples; answers the estimates after it (the version goes up if they changed)."""
    record = _known(state, session)
    lock = _sessions(state).locks.setdefault(session, asyncio.Lock())
    async with lock:  # one batch of a session at a time, in order; the work runs off the event loop
        try:
            await asyncio.to_thread(record.ingest, batch.first_seq, batch.model_dump(exclude={"first_seq"}))
        except BatchError as exc:
            raise HTTPException(422, str(exc)) from None
        return AdaptAnswer(**record.answer())


@router.get("/{session}", response_model=AdaptAnswer)
async def latest(session: str, state: ServiceState = Depends(service_state)):
    return AdaptAnswer(**_known(state, session).answer())


@router.delete("/{session}", status_code=204)
async def delete(session: str, state: ServiceState = Depends(service_state)):
    _known(state, session)
    _sessions(state).sessions.pop(session, None)
    _sessions(state).locks.pop(session, None)
    return Response(status_code=204)
