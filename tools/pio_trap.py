"""A local HTTP proxy that forwards nothing: it records every connection made to it and closes it.

Pointing HTTP(S)_PROXY at it makes any network attempt of a child process (PlatformIO's registry
look-ups, its internet check, telemetry) visible and fail at once instead of after a timeout.
"""
from __future__ import annotations

import socket
import threading


class NetworkTrap:
    """`with NetworkTrap() as trap:` ... `trap.url` for the proxy variables, `trap.attempts` after."""

    def __init__(self):
        self.attempts: list[str] = []
        self._server = socket.create_server(("127.0.0.1", 0))
        self._server.settimeout(0.2)
        self.url = "http://127.0.0.1:%d" % self._server.getsockname()[1]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self._server.close()
        return False

    def _serve(self):
        while not self._stop.is_set():
            try:
                conn, _ = self._server.accept()
            except socket.timeout:
                continue
            with conn:
                conn.settimeout(1.0)
                try:
                    first = conn.recv(1024).split(b"\r\n", 1)[0].decode("latin-1")
                except OSError:
                    first = ""
                self.attempts.append(first or "a connection that sent nothing")
