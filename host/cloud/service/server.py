"""Running the app under uvicorn, with a deadline for request heads (slowloris) and bounded connections."""
from __future__ import annotations

import asyncio
import logging

import uvicorn
from uvicorn.protocols.http.h11_impl import H11Protocol

from host.cloud.service.app import create_app
from host.cloud.service.config import ServiceConfig


def head_timeout_protocol(timeout_s: float) -> type[H11Protocol]:
    """uvicorn's h11 protocol that closes a connection whose request head is not complete in timeout_s.

    uvicorn only times out idle keep-alive connections; a client that trickles a header byte by byte
    would otherwise hold its connection (and a place under limit_concurrency) for ever.
    """

    class HeadTimeoutProtocol(H11Protocol):
        def connection_made(self, transport) -> None:
            super().connection_made(transport)
            self._arm_head_timer()

        def on_response_complete(self) -> None:
            super().on_response_complete()
            self._arm_head_timer()

        def _arm_head_timer(self) -> None:
            cycle = self.cycle
            self.loop.call_later(timeout_s, self._head_deadline, cycle)

        def _head_deadline(self, cycle_when_armed) -> None:
            # No new request began since the timer was armed: the head never arrived.
            if self.cycle is cycle_when_armed and not self.transport.is_closing():
                self.transport.close()

    return HeadTimeoutProtocol


def uvicorn_config(config: ServiceConfig, log_level: str = "info") -> uvicorn.Config:
    return uvicorn.Config(
        create_app(config), host=config.host, port=config.port, log_level=log_level,
        http=head_timeout_protocol(config.head_timeout_s), ws="websockets-sansio",
        limit_concurrency=config.max_connections, timeout_keep_alive=5,
        h11_max_incomplete_event_size=16 * 1024, ws_max_size=64 * 1024, timeout_graceful_shutdown=2,
        access_log=False)


def serve(config: ServiceConfig, log_level: str = "info") -> None:
    handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s:     %(message)s"))
    logger = logging.getLogger("kiwi.cloud")
    logger.addHandler(handler)
    logger.setLevel(log_level.upper())
    server = uvicorn.Server(uvicorn_config(config, log_level))
    asyncio.run(server.serve())
