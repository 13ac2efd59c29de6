"""Measures how fast a busy `kiwi cloud serve` stops on SIGTERM and SIGINT (target: 2 s), and what it leaves.

`python tools/bench_cloud_shutdown.py [--runs 10] [--root DIR]`: each run starts a service with a
state directory, puts work in flight (`service/devload.py`: a 5000-node PRM* roadmap computing, a gain
synthesis, a WebSocket, 20 idle connections, a trickled upload), sends the signal and times the
exit, then the pool workers' end, and checks the state directory (no partial file, every map file
loads with the versions the service had). `--root` serves another checkout to compare.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from host.cloud.service.devload import Busy  # noqa: E402
from host.cloud.service.devserver import ROOT, ServiceProcess, alive, child_pids  # noqa: E402


def one_run(sig: signal.Signals, root: Path, seed: int) -> dict:
    state = Path(tempfile.mkdtemp(prefix="kiwi-state-"))
    service = ServiceProcess("--state-dir", str(state), "--map", "two_obstacles", root=root).start()
    try:
        service.wait_roadmap("two_obstacles")
        busy = Busy(service, seed)
        computing = busy.wait_until_computing()
        time.sleep(0.3)
        workers = child_pids(service.proc.pid)
        versions = {p["map_id"]: p["map_version"] for p in httpx.get(service.url + "/v1/maps", timeout=5).json()}
        t0 = time.monotonic()
        service.proc.send_signal(sig)
        try:
            code = service.proc.wait(60)
        except Exception:
            code = "still running after 60 s"
        exit_s = time.monotonic() - t0
        while any(alive(pid) for pid in workers) and time.monotonic() - t0 < 30:
            time.sleep(0.02)
        workers_s = time.monotonic() - t0
        busy.close()
        service.log.seek(0)
        log = service.log.read().decode(errors="replace")
    finally:
        service.kill()
    try:
        saved = {json.loads(p.read_text())["map_id"]: json.loads(p.read_text())["version"] for p in state.glob("*.json")}
        consistent = saved == versions and not list(state.glob("*.tmp"))
    except (OSError, ValueError, KeyError):
        consistent = False
    return {"exit_s": exit_s, "workers_s": workers_s, "code": code, "traceback": "Traceback" in log,
            "consistent": consistent, "computing": computing, "gains": busy.answers.get("gains")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--root", type=Path, default=ROOT, help="checkout to serve (default: this one)")
    args = parser.parse_args()
    os.environ.pop("PYTHONPATH", None)  # the service imports the --root checkout's host package
    print(f"service from {args.root}, {args.runs} runs a signal, work in flight at each signal")
    for sig in (signal.SIGTERM, signal.SIGINT):
        runs = [one_run(sig, args.root, i) for i in range(args.runs)]
        exit_s = np.array([r["exit_s"] for r in runs])
        workers_s = np.array([r["workers_s"] for r in runs])
        print(f"  {sig.name}: exit median {np.median(exit_s):.2f} s, max {exit_s.max():.2f} s, within 2 s in "
              f"{int((exit_s < 2.0).sum())} of {len(runs)}; workers gone: median {np.median(workers_s):.2f} s, max "
              f"{workers_s.max():.2f} s")
        print(f"    exit codes {sorted({str(r['code']) for r in runs})}; tracebacks in the log: "
              f"{sum(r['traceback'] for r in runs)}; state consistent: {sum(r['consistent'] for r in runs)}; "
              f"roadmap computing at the signal: {sum(r['computing'] for r in runs)}; gain answers "
              f"{sorted({str(r['gains']) for r in runs})}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
