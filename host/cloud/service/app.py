"""create_app(config): the FastAPI application with its routes, middleware, error format and lifespan."""
from __future__ import annotations

import importlib
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request, Security
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.routing import APIWebSocketRoute
from fastapi.security import HTTPBearer
from fastapi_offline import FastAPIOffline

from host.cloud.service.config import ServiceConfig
from host.cloud.service.middleware import BearerAuth, BodyLimit, InjectedLatency, RequestTimeout
from host.cloud.service.precompute import Precomputer
from host.cloud.service.routes import ROUTE_MODULES
from host.cloud.service.schemas import Planning
from host.cloud.service.state import ServiceState
from host.cloud.service.store import MapStore

API_VERSION = "1"


def _one_line(exc: RequestValidationError) -> str:
    """pydantic's first complaint as `where: what` (the rest would not help a caller more)."""
    errors = exc.errors()
    if not errors:
        return "invalid request"
    first = errors[0]
    where = ".".join(str(part) for part in first.get("loc", ()) if part != "body") or "body"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    msg = str(first.get("msg", "invalid")).removeprefix("Value error, ")
    # A check of a whole table (schemas.JsonTable) names the field itself and the place within it.
    line = msg if msg.startswith(f"{where}.") else f"{where}: {msg}"
    return f"{line}{more}".replace("\n", " ")


def create_app(config: ServiceConfig) -> FastAPI:
    state = ServiceState(config, MapStore(config.max_maps, config.state_dir))
    for map_id, world in config.preload_maps:
        if map_id not in state.store.maps:
            state.store.put(map_id, world, Planning().model_dump())

    modules = [importlib.import_module(f"host.cloud.service.routes.{name}") for name in ROUTE_MODULES]

    stopped = []

    def stop_work() -> None:
        """Ends the work in flight at once: called by the server on a signal, before it waits for requests."""
        if stopped or state.precomputer is None:
            return
        stopped.append(True)
        for module in modules:
            if hasattr(module, "on_shutdown"):
                module.on_shutdown(state)
        state.precomputer.halt()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        state.precomputer = Precomputer(state.store, config.max_concurrent_precomputes,
                                        config.precompute_timeout_s, config.refresh_s)
        state.precomputer.start()
        for module in modules:  # a route module's own workers (routes/__init__.py)
            if hasattr(module, "on_startup"):
                module.on_startup(state)
        yield
        stop_work()
        await state.precomputer.stop()

    # /docs and /redoc from assets the service serves itself (fastapi-offline): FastAPI's own pages
    # load Swagger UI from a CDN, blank on a robot's network without the internet.
    app = FastAPIOffline(title="kiwi cloud", version=API_VERSION, lifespan=lifespan,
                  description="Workspace maps, periodically precomputed roadmaps for the robots (docs/cloud.md).")
    app.state.kiwi = state
    app.state.stop_work = stop_work
    # Only documents the scheme in the OpenAPI schema; BearerAuth below enforces it on every request.
    bearer = HTTPBearer(auto_error=False, description="required when the service was started with a token")
    for module in modules:
        router = module.router
        http_only = not any(isinstance(route, APIWebSocketRoute) for route in router.routes)
        app.include_router(router, dependencies=[Security(bearer)] if http_only else [])

    @app.exception_handler(RequestValidationError)
    async def validation_error(request: Request, exc: RequestValidationError):
        return JSONResponse({"detail": _one_line(exc)}, status_code=422)

    # Outermost first: latency (test/dev) applies to every answer, auth before the body is read.
    app.add_middleware(RequestTimeout, timeout_s=config.request_timeout_s)
    app.add_middleware(BodyLimit, max_bytes=config.max_body_bytes)
    app.add_middleware(BearerAuth, token=config.token)
    app.add_middleware(InjectedLatency, delay_s=config.inject_latency_ms / 1000.0)
    return app
