"""Work in flight on a running service, for the tests and bench of its shutdown: a big roadmap, a gain
synthesis, a WebSocket, idle connections and a trickled upload, all at once."""
from __future__ import annotations

import socket
import threading
import time
from contextlib import ExitStack

import httpx
from websockets.sync.client import connect

from host.cloud.service.devserver import ServiceProcess


class Busy:
    def __init__(self, service: ServiceProcess, seed: int = 0):
        from host.cloud.shared.control_wire import config_to_dict
        from host.cloud.study.maps import random_world_dict
        from host.control.config import load_controller_config
        from host.robot import load_robot

        self.service, self.answers, self.sockets = service, {}, []
        world = random_world_dict(seed + 3)
        # A fresh decay rate each time: never an answer from the cache.
        controller = {**config_to_dict(load_controller_config()), "pdc": {"decay_rate": 2.0 + 0.01 * (seed % 50)}}
        jobs = {"map": ("PUT", "/v1/maps/big", {"world": world, "planning": {"kind": "prm_star", "node_count": 5000}}),
                "gains": ("POST", "/v1/gains", {"robot": load_robot().to_dict(), "controller": controller})}
        self.threads = [threading.Thread(target=self._call, args=(name, *job), daemon=True) for name, job in jobs.items()]
        self._stack = ExitStack()
        self.ws = self._stack.enter_context(connect(f"ws://{service.host}:{service.port}/v1/maps/two_obstacles/updates",
                                                    open_timeout=5, additional_headers=service.headers()))
        for _ in range(20):
            self.sockets.append(socket.create_connection((service.host, service.port)))
        upload = socket.create_connection((service.host, service.port))
        upload.sendall(b"PUT /v1/maps/slow HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                       b"Content-Length: 1000\r\n\r\n{")
        self.sockets.append(upload)
        for thread in self.threads:
            thread.start()

    def _call(self, name, method, path, body) -> None:
        try:
            response = httpx.request(method, self.service.url + path, json=body, headers=self.service.headers(),
                                     timeout=30)
            self.answers[name] = response.status_code
        except httpx.HTTPError as exc:
            self.answers[name] = type(exc).__name__

    def wait_until_computing(self, timeout_s: float = 10.0) -> bool:
        """True once the big roadmap's precompute is running (the synthesis was sent with it)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                info = httpx.get(self.service.url + "/v1/maps/big", headers=self.service.headers(), timeout=2)
                if info.status_code == 200 and info.json()["computing"]:
                    return True
            except httpx.HTTPError:
                pass
            time.sleep(0.02)
        return False

    def close(self) -> None:
        for thread in self.threads:
            thread.join(10)
        self._stack.close()
        for sock in self.sockets:
            sock.close()
