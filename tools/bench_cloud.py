"""Measures the cloud split: roadmap precompute, bytes, robot-side queries and path quality on 10 m x 10 m
maps with 20 obstacles; then the client under injected latency and a service outage (loop-call times)."""
from __future__ import annotations

import gzip
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from host.cloud.robot.client import CloudClient  # noqa: E402
from host.cloud.robot.planner import RoadmapPlanner  # noqa: E402
from host.cloud.service.devserver import ServiceProcess  # noqa: E402
from host.cloud.shared.geometry import ObstacleSet  # noqa: E402
from host.cloud.shared.roadmap import PlanningParams, build_roadmap  # noqa: E402
from host.cloud.shared.wire import decode_roadmap, encode_roadmap  # noqa: E402
from host.cloud.study.maps import free_queries, random_world, random_world_dict  # noqa: E402
from host.cloud.study.optimum import VisibilityGraph  # noqa: E402

MAP_SEEDS = (1, 2, 3, 4, 5)
QUERIES_PER_MAP = 100


def quality(kind: str) -> None:
    build_s, sizes, gz, query_ms, ratios, raw, width, solved, total = [], [], [], [], [], [], [], 0, 0
    for seed in MAP_SEEDS:
        world, world_dict = random_world(seed), random_world_dict(seed)
        obstacles = ObstacleSet.from_world(world)
        params = PlanningParams(kind=kind, node_count=1000, seed=seed)
        build_roadmap(obstacles, params)  # warm caches; the next build is the one timed
        roadmap = build_roadmap(obstacles, params)
        build_s.append(roadmap.build_s)
        payload = encode_roadmap(roadmap, "bench", 1, 1, world_dict)
        sizes.append(len(payload))
        gz.append(len(gzip.compress(payload, 6)))
        planner = RoadmapPlanner(decode_roadmap(payload, "bench").roadmap, obstacles)
        inner = VisibilityGraph(obstacles, params.clearance_m)
        outer = VisibilityGraph(obstacles, params.clearance_m, outer=True)
        queries = [((world.start.x_m, world.start.y_m), (world.goal.x_m, world.goal.y_m))]
        queries += free_queries(obstacles, params.clearance_m, QUERIES_PER_MAP - 1, seed, 3.0)
        for start, goal in queries:
            result = planner.query(start, goal)
            query_ms.append(result.query_s * 1e3)
            low, high = inner.length(start, goal), outer.length(start, goal)
            if not np.isfinite(low):
                continue
            total += 1
            if np.isfinite(high):  # the grown pieces can close a passage the true obstacles leave open
                width.append(high / low - 1)
            if result.ok:
                solved += 1
                ratios.append(result.length_m / low)
                raw.append(result.raw_length_m / low)
    q, r, w = np.array(query_ms), np.array(ratios), np.array(raw)
    print(f"  {kind:9s} precompute median {np.median(build_s) * 1e3:5.1f} ms, max {max(build_s) * 1e3:5.1f} ms | "
          f"bytes {np.mean(sizes):6.0f} ({np.mean(gz):6.0f} gzipped) | query median {np.median(q):.2f} ms, "
          f"p95 {np.percentile(q, 95):.2f}, max {q.max():.2f} ms | solved {solved}/{total}")
    print(f"  {'':9s} length/optimum after shortcut: mean {r.mean():.3f}, p95 {np.percentile(r, 95):.3f}, "
          f"max {r.max():.3f}, within 10 %: {np.mean(r <= 1.10):.1%} | before: mean {w.mean():.3f}, "
          f"p95 {np.percentile(w, 95):.3f} | optimum bracket width max {max(width):.2%}")


class Loop:
    """A 15 ms loop thread timing each client call; reports an obstacle about once a second."""

    def __init__(self, client: CloudClient, start, goal):
        self.client, self.start, self.goal = client, start, goal
        self.times_s: dict[str, list[float]] = {"latest_plan": [], "query": [], "status": [], "report": []}
        self.stopping = False
        self.reporting = False  # set once the merge round trip was timed, so reports do not blur it
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        cycle, rng = 0, np.random.default_rng(0)
        while not self.stopping:
            calls = [("latest_plan", self.client.latest_plan), ("query", lambda: self.client.query(self.start, self.goal)),
                     ("status", self.client.status)]
            if self.reporting and cycle % 67 == 66:
                x, y = rng.uniform(1, 3), rng.uniform(-1.5, 1.5)
                calls.append(("report", lambda: self.client.report_obstacle(x, y, 0.05)))
            for name, call in calls:
                t0 = time.perf_counter()
                call()
                self.times_s[name].append(time.perf_counter() - t0)
            cycle += 1
            time.sleep(0.015)

    def stop(self) -> str:
        self.stopping = True
        self.thread.join()
        every = np.concatenate([np.array(v) for v in self.times_s.values() if v]) * 1e3
        worst = {k: max(v) * 1e3 for k, v in self.times_s.items() if v}
        return (f"{len(every)} calls: median {np.median(every):.3f} ms, p99 {np.percentile(every, 99):.3f} ms, "
                f"max {every.max():.3f} ms (" + ", ".join(f"{k} {v:.3f}" for k, v in worst.items()) + ")")


def _until(predicate, timeout_s: float) -> float | None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if predicate():
            return time.monotonic() - t0
        time.sleep(0.005)
    return None


def latency(latency_ms: int) -> None:
    with ServiceProcess("--map", "two_obstacles", "--inject-latency-ms", str(latency_ms)) as service:
        service.wait_roadmap("two_obstacles")
        t_start = time.monotonic()
        client = CloudClient(service.url, "two_obstacles", poll_s=0.5).start()
        loop = Loop(client, (0.0, 0.0), (4.0, 0.0))
        _until(lambda: client.status().state == "fresh", 20)
        fresh = time.monotonic() - t_start
        _until(lambda: client.latest_plan() is not None, 20)
        planned = time.monotonic() - t_start
        client.report_obstacle(2.2, 0.0, 0.1)
        merged = _until(lambda: int((client.status().roadmap_version or "0.0").split(".")[0]) >= 2, 30)
        loop.reporting = True
        time.sleep(3.0)
        figures = loop.stop()
        client.stop()
    print(f"  {latency_ms:5d} ms injected: fresh after {fresh:.2f} s, first plan {planned:.2f} s, reported obstacle "
          f"in the next roadmap after {merged:.2f} s | {figures}")


def outage() -> None:
    with tempfile.TemporaryDirectory() as state:
        service = ServiceProcess("--map", "two_obstacles", "--state-dir", state).start()
        service.wait_roadmap("two_obstacles")
        client = CloudClient(service.url, "two_obstacles", poll_s=0.5, stale_after_s=2.0, backoff_max_s=2.0).start()
        loop = Loop(client, (0.0, 0.0), (4.0, 0.0))
        loop.reporting = True
        _until(lambda: client.status().state == "fresh", 20)
        _until(lambda: client.latest_plan() is not None, 20)
        plan = client.latest_plan()
        service.kill()
        stale = _until(lambda: client.status().state == "stale", 20)
        time.sleep(4.0)
        kept = client.latest_plan() is not None and client.latest_plan().ok
        status = client.status()
        t0 = time.monotonic()
        service = ServiceProcess("--map", "two_obstacles", "--state-dir", state, port=service.port).start()
        back = _until(lambda: client.status().state == "fresh", 30)
        figures = loop.stop()
        version = client.status().roadmap_version
        client.stop()
        service.kill()
    print(f"  killed: stale after {stale:.2f} s (stale_after_s 2), plan kept: {kept} (was {plan.roadmap_version}), "
          f"backoff {status.backoff_s:.2f} s, {status.counters['network']} failed attempts")
    print(f"  restarted: fresh again {back:.2f} s after the restart began ({time.monotonic() - t0:.1f} s ago), "
          f"roadmap {version} | {figures}")


def main() -> int:
    print("1000-node roadmaps on seeded random 10 m x 10 m maps with 20 obstacles "
          f"(seeds {MAP_SEEDS}, {QUERIES_PER_MAP} queries each; optimum: inscribed visibility graph, a lower bound)")
    for kind in ("prm", "prm_star", "lazy_prm"):
        quality(kind)
    print("client against the real service (scenario two_obstacles), 15 ms loop thread calling it:")
    for latency_ms in (0, 50, 200, 1000):
        latency(latency_ms)
    print("outage (SIGKILL mid-run, restart on the same port with the same state dir):")
    outage()
    return 0


if __name__ == "__main__":
    sys.exit(main())
