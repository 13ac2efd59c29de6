"""The service's settings: where it listens, who may talk to it, and the limits that keep it responsive."""
from __future__ import annotations

import ipaddress
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class ServiceConfig:
    host: str = "127.0.0.1"
    port: int = 8000
    token: str | None = None
    state_dir: Path | None = None          # maps survive a restart when set
    refresh_s: float = 60.0                # periodic re-precomputation of every map's roadmap
    inject_latency_ms: float = 0.0         # test/dev: delay every response by this much
    max_body_bytes: int = 1024 * 1024
    request_timeout_s: float = 10.0
    head_timeout_s: float = 10.0           # a connection must send a complete request head within this
    idle_timeout_s: float = 2.0            # a new connection that sends nothing for this long is closed
    max_head_bytes: int = 16 * 1024
    max_waiting_per_address: int = 16      # connections without a complete request head, per client address
    max_waiting: int = 100                 # the same over all addresses: half of max_connections stays for requests
    max_concurrent_precomputes: int = 1
    precompute_timeout_s: float = 60.0
    max_connections: int = 200
    max_maps: int = 64
    preload_maps: tuple[tuple[str, dict], ...] = ()   # (map id, world dict) put at start unless already held


def is_loopback(host: str) -> bool:
    """True for localhost and addresses in 127.0.0.0/8 or ::1."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
