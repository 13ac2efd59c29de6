"""Running the app under uvicorn, with the connection limits of connections.py (head size, deadlines, floods)."""
from __future__ import annotations

import asyncio
import logging

import uvicorn

from host.cloud.service.app import create_app
from host.cloud.service.config import ServiceConfig
from host.cloud.service.connections import ConnectionLimits, guarded_protocol


def uvicorn_config(config: ServiceConfig, log_level: str = "info") -> uvicorn.Config:
    return uvicorn.Config(
        create_app(config), host=config.host, port=config.port, log_level=log_level,
        http=guarded_protocol(ConnectionLimits(
            max_head_bytes=config.max_head_bytes, head_timeout_s=config.head_timeout_s,
            idle_timeout_s=config.idle_timeout_s, max_waiting_per_address=config.max_waiting_per_address,
            max_waiting=config.max_waiting)), ws="websockets-sansio",
        limit_concurrency=config.max_connections, timeout_keep_alive=5,
        h11_max_incomplete_event_size=config.max_head_bytes, ws_max_size=64 * 1024, timeout_graceful_shutdown=2,
        access_log=False)


def serve(config: ServiceConfig, log_level: str = "info") -> None:
    handler = logging.StreamHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s:     %(message)s"))
    logger = logging.getLogger("kiwi.cloud")
    logger.addHandler(handler)
    logger.setLevel(log_level.upper())
    server = uvicorn.Server(uvicorn_config(config, log_level))
    asyncio.run(server.serve())
