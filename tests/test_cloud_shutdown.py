"""`kiwi cloud serve` stops promptly on SIGTERM and SIGINT with work in flight, and its state directory reloads."""
import json
import signal
import time

import httpx
import pytest

from host.cloud.service.devload import Busy
from host.cloud.service.devserver import ServiceProcess, alive, child_pids

# CI-safe bound; the target (2 s) is measured over many runs by tools/bench_cloud_shutdown.py.
EXIT_WITHIN_S = 5.0


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_busy_service_stops_within_the_bound_and_its_state_reloads(tmp_path, sig):
    state = tmp_path / "state"
    service = ServiceProcess("--state-dir", str(state), "--map", "two_obstacles").start()
    try:
        service.wait_roadmap("two_obstacles")
        busy = Busy(service)
        assert busy.wait_until_computing(), "the big roadmap never started"
        time.sleep(0.3)  # the synthesis reaches its worker
        workers = child_pids(service.proc.pid)
        assert workers, "no pool worker to stop"
        before = {p["map_id"]: p["map_version"] for p in httpx.get(service.url + "/v1/maps", timeout=5).json()}
        t0 = time.monotonic()
        service.proc.send_signal(sig)
        code = service.proc.wait(30)
        took_s = time.monotonic() - t0
        busy.close()
        service.log.seek(0)
        log = service.log.read().decode(errors="replace")
    finally:
        service.kill()
    assert took_s < EXIT_WITHIN_S, f"{took_s:.2f} s"
    assert code == 0 and log.rstrip().endswith("kiwi cloud: stopped"), log[-1500:]
    assert "Traceback" not in log, log[-3000:]
    assert busy.answers.get("gains") in (200, 503), busy.answers  # answered, not cut off: 503 says retry
    deadline = time.monotonic() + 2.0
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if alive(pid)], "a pool worker outlived the service"

    assert not list(state.glob("*.tmp"))
    files = {json.loads(p.read_text())["map_id"]: json.loads(p.read_text()) for p in state.glob("*.json")}
    assert {k: v["version"] for k, v in files.items()} == before
    with ServiceProcess("--state-dir", str(state)) as again:
        after = {p["map_id"]: p["map_version"] for p in httpx.get(again.url + "/v1/maps", timeout=5).json()}
        assert after == before
        assert again.wait_roadmap("two_obstacles")["generation"] > files["two_obstacles"]["generation"]
