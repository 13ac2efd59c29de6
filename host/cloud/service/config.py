"""The service's settings: where it listens, who may talk to it, and the limits that keep it responsive."""
from __future__ import annotations

import ipaddress
import re
import socket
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
    """True for addresses in 127.0.0.0/8 and ::1, and for names that resolve to nothing else (localhost).

    Only processes on this machine can reach a loopback address (the kernel drops packets to one that
    arrive from outside), so every one of them is as private as 127.0.0.1: a token would guard it
    against nobody that 127.0.0.1 is not guarded against too.
    """
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        pass
    if host != "localhost":
        return False  # a name that may resolve elsewhere tomorrow is not taken on trust
    try:
        infos = socket.getaddrinfo(host, None)
    except OSError:
        return False
    return bool(infos) and all(ipaddress.ip_address(info[4][0]).is_loopback for info in infos)


# The token is what stands between the network and the maps: it must be one an attacker cannot guess,
# and it must travel unchanged in `Authorization: Bearer TOKEN` (RFC 6750's b64token: no whitespace,
# which an HTTP header also strips from the ends, so a token of spaces would match an empty header).
MIN_TOKEN_CHARS = 16
MIN_TOKEN_DISTINCT = 6
TOKEN_PATTERN = r"[A-Za-z0-9._~+/-]+=*"


def weak_token_reason(token: str) -> str | None:
    """Why a token is refused, or None. The rule, once: at least 16 characters of RFC 6750's token
    alphabet, at least 6 different ones, and at most 2/3 of its neighbouring pairs repeats or steps by
    one ("aaaa", "abcd", "4321"): the placeholders people type rather than the random ones they should.
    Random tokens pass: of 50,000 `secrets.token_hex(8)` (16 characters) 4 had fewer than 6 different
    characters and none was mostly runs."""
    if not re.fullmatch(TOKEN_PATTERN, token):
        return "the token may hold only letters, digits and -._~+/ (and = at its end): no spaces or other characters"
    if len(token) < MIN_TOKEN_CHARS:
        return f"the token must be at least {MIN_TOKEN_CHARS} characters"
    if len(set(token)) < MIN_TOKEN_DISTINCT:
        return f"the token must have at least {MIN_TOKEN_DISTINCT} different characters"
    steps = sum(abs(ord(a) - ord(b)) <= 1 for a, b in zip(token, token[1:]))
    if 3 * steps > 2 * (len(token) - 1):
        return "the token is mostly runs (repeated or consecutive characters); use a random one"
    return None
