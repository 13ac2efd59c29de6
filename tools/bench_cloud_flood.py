"""Measures an authenticated client's requests while idle TCP connections flood the cloud service.

`python tools/bench_cloud_flood.py [--idle 200] [--sources 1] [--seconds 12] [--root DIR]`: a
service with a token on loopback; N sockets that connect and never send a byte, from one address or
spread over `--sources` loopback addresses (127.0.x.y), each reopened as soon as the service closes
it (the renewal an attacker would do); meanwhile a client with the token asks GET /v1/maps every
0.1 s on a fresh connection. Prints the answers by status, latency, and the longest time without a
successful answer. `--root` serves another checkout (e.g. an older commit unpacked with git archive)
to compare.
"""
from __future__ import annotations

import argparse
import os
import selectors
import socket
import sys
import threading
import time
from pathlib import Path

import httpx
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from host.cloud.service.devserver import ROOT, ServiceProcess  # noqa: E402

TOKEN = "bench-flood-token-5d1e8a3f92c4"


class Flood:
    """N idle connections spread over source addresses; each one the service closes is opened again."""

    def __init__(self, port: int, count: int, sources: list[str]):
        self.port, self.sources = port, sources
        self.selector = selectors.DefaultSelector()
        self.opened = self.closed_by_service = self.failed = 0
        self.stop = threading.Event()
        for i in range(count):
            self._open(sources[i % len(sources)])

    def _open(self, source: str) -> None:
        sock = socket.socket()
        try:
            sock.bind((source, 0))
            sock.connect(("127.0.0.1", self.port))
        except OSError:
            self.failed += 1
            sock.close()
            return
        sock.setblocking(False)
        self.selector.register(sock, selectors.EVENT_READ, source)
        self.opened += 1

    def run(self) -> None:
        while not self.stop.is_set():
            for key, _ in self.selector.select(0.05):
                try:
                    data = key.fileobj.recv(4096)
                except OSError:
                    data = b""
                if not data:
                    self.selector.unregister(key.fileobj)
                    key.fileobj.close()
                    self.closed_by_service += 1
                    self._open(key.data)

    def close(self) -> None:
        self.stop.set()
        for key in list(self.selector.get_map().values()):
            key.fileobj.close()


def measure(url: str, seconds: float) -> dict:
    statuses: dict[str, int] = {}
    ok_ms, ok_times = [], []
    t_start = time.monotonic()
    # A fresh connection each time (no keep-alive): the case a flood of connections hurts.
    client = httpx.Client(headers={"authorization": f"Bearer {TOKEN}"}, timeout=15,
                          limits=httpx.Limits(max_keepalive_connections=0))
    while time.monotonic() - t_start < seconds:
        t0 = time.monotonic()
        try:
            status = str(client.get(url + "/v1/maps").status_code)
        except httpx.HTTPError as exc:
            status = type(exc).__name__
        elapsed = time.monotonic() - t0
        statuses[status] = statuses.get(status, 0) + 1
        if status == "200":
            ok_ms.append(elapsed * 1e3)
            ok_times.append(time.monotonic() - t_start)
        time.sleep(max(0.0, 0.1 - elapsed))
    client.close()
    marks = [0.0, *ok_times, seconds]
    return {"statuses": statuses, "ok_ms": ok_ms, "longest_gap_s": max(b - a for a, b in zip(marks, marks[1:]))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--idle", type=int, default=200)
    parser.add_argument("--sources", type=int, default=1, help="loopback source addresses the flood spreads over")
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--root", type=Path, default=ROOT, help="checkout to serve (default: this one)")
    args = parser.parse_args()
    os.environ.pop("PYTHONPATH", None)  # the service imports the --root checkout's host package
    sources = [f"127.0.{1 + i // 250}.{1 + i % 250}" for i in range(args.sources)]
    with ServiceProcess("--map", "two_obstacles", token=TOKEN, root=args.root) as service:
        baseline = measure(service.url, 2.0)
        flood = Flood(service.port, args.idle, sources)
        thread = threading.Thread(target=flood.run, daemon=True)
        thread.start()
        try:
            during = measure(service.url, args.seconds)
        finally:
            flood.close()
            thread.join(2)
    print(f"service from {args.root}; {args.idle} idle connections from {len(sources)} address(es), "
          f"{args.seconds:g} s, reopened when closed")
    for name, result in (("no flood", baseline), ("flood", during)):
        ok = np.array(result["ok_ms"]) if result["ok_ms"] else np.array([np.nan])
        print(f"  {name:8s} answers {result['statuses']}; 200s: median {np.median(ok):.1f} ms, "
              f"p95 {np.percentile(ok, 95):.1f} ms, max {ok.max():.1f} ms; longest without a 200: "
              f"{result['longest_gap_s']:.2f} s")
    print(f"  flood connections opened {flood.opened}, closed by the service {flood.closed_by_service}, "
          f"failed to open {flood.failed}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
