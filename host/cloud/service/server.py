"""Running the app under uvicorn, with the connection limits of connections.py (head size, deadlines, floods)."""
from __future__ import annotations

import asyncio
import logging
import signal

import uvicorn

from host.cloud.service.app import create_app
from host.cloud.service.config import ServiceConfig
from host.cloud.service.connections import ConnectionLimits, guarded_protocol

# Time a request in flight gets to finish once a signal came (the target is a stop within 2 s).
GRACE_S = 1.0


def uvicorn_config(config: ServiceConfig, log_level: str = "info") -> uvicorn.Config:
    return uvicorn.Config(
        create_app(config), host=config.host, port=config.port, log_level=log_level,
        http=guarded_protocol(ConnectionLimits(
            max_head_bytes=config.max_head_bytes, head_timeout_s=config.head_timeout_s,
            idle_timeout_s=config.idle_timeout_s, max_waiting_per_address=config.max_waiting_per_address,
            max_waiting=config.max_waiting)), ws="websockets-sansio",
        limit_concurrency=config.max_connections, timeout_keep_alive=5,
        h11_max_incomplete_event_size=config.max_head_bytes, ws_max_size=64 * 1024,
        timeout_graceful_shutdown=GRACE_S, access_log=False)


class StoppingServer(uvicorn.Server):
    """uvicorn's server that, on a signal, ends the app's work in flight before waiting for its requests.

    uvicorn waits up to timeout_graceful_shutdown for requests, then cancels them (a traceback in
    the log), and only then runs the app's shutdown; a request waiting for a gain synthesis would
    hold the whole grace period. Ending the work first answers such requests with 503 at once.
    """

    def __init__(self, config: uvicorn.Config, stop_work):
        super().__init__(config)
        self.stop_work = stop_work

    async def shutdown(self, sockets=None) -> None:
        self.stop_work()
        await super().shutdown(sockets)


def serve(config: ServiceConfig, log_level: str = "info") -> None:
    handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s:     %(message)s"))
    logger = logging.getLogger("kiwi.cloud")
    logger.addHandler(handler)
    logger.setLevel(log_level.upper())
    server_config = uvicorn_config(config, log_level)
    # uvicorn re-raises the signal it stopped for once it is done; SIGTERM's default would then kill
    # the process before the interpreter's exit and the CLI's last line. Ignored then: the work is done.
    previous = signal.signal(signal.SIGTERM, lambda *_: None)
    try:
        asyncio.run(StoppingServer(server_config, server_config.app.state.stop_work).serve())
    finally:
        signal.signal(signal.SIGTERM, previous)
