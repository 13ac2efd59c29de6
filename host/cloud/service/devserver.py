"""A real `kiwi cloud serve` in a subprocess on a free loopback port, for tests and the bench."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[3]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ServiceProcess:
    """start() launches the service and waits until /v1/health answers; kill() is a hard SIGKILL."""

    def __init__(self, *extra_args: str, port: int | None = None, token: str | None = None, root: Path = ROOT,
                 host: str = "127.0.0.1"):
        self.root = root  # the checkout whose `host` package is served (a bench may compare two)
        self.host = host
        self.port = port or free_port()
        self.token = token
        self.extra_args = list(extra_args)
        self.proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def headers(self) -> dict:
        return {"authorization": f"Bearer {self.token}"} if self.token else {}

    def start(self, timeout_s: float = 20.0) -> "ServiceProcess":
        args = [sys.executable, "-m", "host.cli", "cloud", "serve", "--host", self.host, "--port", str(self.port),
                "--log-level", "warning", *self.extra_args]
        if self.token:
            args += ["--token", self.token]
        # The log goes to a file: a pipe nobody reads would fill up and stall the service.
        self.log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(args, cwd=self.root, stdout=subprocess.DEVNULL, stderr=self.log,
                                     env={**os.environ, "PYTHONUNBUFFERED": "1"})
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                self.log.seek(0)
                raise RuntimeError(f"the service exited: {self.log.read().decode(errors='replace')[-2000:]}")
            try:
                httpx.get(self.url + "/v1/health", headers=self.headers(), timeout=5.0)  # injected latency
                return self
            except httpx.HTTPError:
                time.sleep(0.1)
        self.kill()
        raise RuntimeError(f"the service did not answer on port {self.port} within {timeout_s} s")

    def wait_roadmap(self, map_id: str, min_map_version: int = 1, timeout_s: float = 20.0) -> dict:
        """Polls GET /v1/maps/{id} until its roadmap is for at least min_map_version."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            info = httpx.get(f"{self.url}/v1/maps/{map_id}", headers=self.headers(), timeout=5).json()
            roadmap = info.get("roadmap")
            if roadmap and roadmap["map_version"] >= min_map_version:
                return info
            time.sleep(0.05)
        raise TimeoutError(f"no roadmap for map {map_id} version {min_map_version} within {timeout_s} s")

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        self.proc = None

    def __enter__(self) -> "ServiceProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.kill()


def child_pids(pid: int) -> list[int]:
    """The processes whose parent is pid (the service's pool workers), from /proc."""
    children = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            children.append(int(stat.parent.name))
    return children


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}/stat").exists() and " Z " not in Path(f"/proc/{pid}/stat").read_text()
