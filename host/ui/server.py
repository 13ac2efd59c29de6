"""`kiwi ui`'s web server: uvicorn on the app, in the foreground or (tests, benchmarks) in a thread of its own."""
from __future__ import annotations

import asyncio
import threading
import time

import uvicorn


def uvicorn_config(app, host: str, port: int) -> uvicorn.Config:
    return uvicorn.Config(app, host=host, port=port, log_level="warning", ws="websockets-sansio",
                          ws_max_size=8 * 1024 * 1024, limit_concurrency=64, timeout_keep_alive=5,
                          timeout_graceful_shutdown=1, access_log=False)


def serve(app, host: str, port: int) -> None:
    asyncio.run(uvicorn.Server(uvicorn_config(app, host, port)).serve())


class ServerThread:
    """The app served in a background thread; `port` 0 picks a free one (read it back from .port)."""

    def __init__(self, app, host: str = "127.0.0.1", port: int = 0):
        self.server = uvicorn.Server(uvicorn_config(app, host, port))
        self.host = host
        self.thread = threading.Thread(target=self.server.run, name="kiwi-ui-http", daemon=True)

    def start(self, timeout_s: float = 10.0) -> "ServerThread":
        self.thread.start()
        deadline = time.monotonic() + timeout_s
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("the ui server did not start")
            time.sleep(0.02)
        return self

    @property
    def port(self) -> int:
        return self.server.servers[0].sockets[0].getsockname()[1]

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(5)
