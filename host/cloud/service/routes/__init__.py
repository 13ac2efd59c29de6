"""The API's route modules, one service each; create_app() includes every module named in ROUTE_MODULES.

Each module defines `router` (a fastapi.APIRouter with its own /v1/... prefix and tag) and reaches
the shared state through `Depends(service_state)` (host/cloud/service/state.py): the config, the
map store and the precomputer with its bounded process pool. Heavy work goes to that pool (or a
pool of the module's own, started in an `on_startup(state)` hook), never into a handler.

A module may define `on_startup(state)` and `on_shutdown(state)` (called by create_app's lifespan)
and keep what it starts in `state.services`: `gains` (controller gain synthesis, its own process
pool) and `adaptation` (the adaptive law's slow updates from streamed telemetry) do.
"""

ROUTE_MODULES = ("health", "maps", "roadmaps", "updates", "gains", "adaptation")
