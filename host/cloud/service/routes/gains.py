"""POST /v1/gains: P of (17) and the PDC LMI gains for a robot description, computed in a worker with a deadline."""
from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException
from fastapi.responses import JSONResponse

from host.cloud.service import gains_math
from host.cloud.service.control_schemas import GainsAnswer, GainsRequest
from host.cloud.service.gains_pool import Busy, GainsPool, Overdue
from host.cloud.service.state import ServiceState, service_state
from host.cloud.shared.control_wire import config_to_dict, inputs_hash

router = APIRouter(prefix="/v1", tags=["controller"])


def on_startup(state: ServiceState) -> None:
    # Under the service's own request deadline, so a stuck solve is answered (503) by this route.
    deadline = min(20.0, 0.8 * state.config.request_timeout_s)
    state.services["gains"] = GainsPool(workers=1, deadline_s=deadline)


def on_shutdown(state: ServiceState) -> None:
    pool = state.services.pop("gains", None)
    if pool is not None:
        pool.close()


@router.post("/gains", response_model=GainsAnswer,
             responses={422: {"description": "the robot or controller does not validate, or the LMIs are infeasible"},
                        503: {"description": "too many syntheses in flight, or one took longer than the deadline"}})
async def gains(request: GainsRequest, state: ServiceState = Depends(service_state)):
    """Validates the inputs (as host.robot.robot_from_dict and host.control.config.config_from_dict do), then
    solves the Lyapunov equation (17) on the reference model and the PDC LMIs (host.control.pdc.synthesize)."""
    try:
        robot, cfg = gains_math.validated(request.robot, request.controller)
    except gains_math.GainsInputError as exc:
        raise HTTPException(422, str(exc)) from None
    source = "request" if request.controller is not None else "service default"
    key = inputs_hash(robot, cfg)
    pool: GainsPool = state.services["gains"]
    answer = pool.cached(key)
    cached = answer is not None
    if answer is None:
        try:
            # The validated, canonical inputs go to the worker: the hash is of exactly what is solved.
            answer = await pool.compute(key, robot.to_dict(), config_to_dict(cfg))
        except (Busy, Overdue) as exc:
            return JSONResponse({"detail": str(exc)}, 503, {"retry-after": "1"})
        except ValueError as exc:  # LmiInfeasible, UnstableReferenceModel: the inputs admit no gains
            raise HTTPException(422, " ".join(str(exc).split())[:300]) from None
        except Exception as exc:  # anything else the solver raised: still one line, never a traceback
            return JSONResponse({"detail": f"gain synthesis failed: {type(exc).__name__}: {exc}"[:300]}, 500)
    return GainsAnswer(**answer, controller_source=source, cached=cached)
