"""Background roadmap precomputation: on every map change and periodically, in a bounded process pool."""
from __future__ import annotations

import asyncio
import logging
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from host.cloud.service.store import MapStore, RoadmapRecord
from host.cloud.service.worker_watchdog import exit_with_parent

log = logging.getLogger("kiwi.cloud")


def compute_roadmap_payload(map_id: str, map_version: int, generation: int, world_dict: dict,
                            planning: dict) -> tuple[bytes, bytes, int, int, float]:
    """Runs in a worker process: world -> roadmap -> message (bytes, gzipped, nodes, edges, build seconds)."""
    import gzip

    from host.cloud.shared.geometry import ObstacleSet
    from host.cloud.shared.roadmap import PlanningParams, build_roadmap
    from host.cloud.shared.wire import encode_roadmap
    from host.world.load import world_from_dict

    params = PlanningParams(**{**planning, "seed": planning.get("seed", 0) * 1_000_003 + generation})
    roadmap = build_roadmap(ObstacleSet.from_world(world_from_dict(world_dict, f"map {map_id}")), params)
    payload = encode_roadmap(roadmap, map_id, map_version, generation, world_dict)
    # Compressed once here rather than per request: robots poll, the roadmap changes rarely.
    return payload, gzip.compress(payload, 6), len(roadmap.nodes), len(roadmap.edges), roadmap.build_s


class Precomputer:
    """Owns the worker pool; `request(map_id)` queues a map (once, however often it is asked)."""

    def __init__(self, store: MapStore, workers: int, timeout_s: float, refresh_s: float):
        self.store, self.workers, self.timeout_s, self.refresh_s = store, workers, timeout_s, refresh_s
        self.pending: set[str] = set()
        self.queue: asyncio.Queue[str] = asyncio.Queue()
        self.subscribers: dict[str, set[asyncio.Queue]] = {}
        self.pool = self._new_pool()
        self.running = 0
        self.completed = 0
        self._tasks: list[asyncio.Task] = []

    def _new_pool(self) -> ProcessPoolExecutor:
        # Spawned workers: forking a process that runs an event loop and threads is unsafe.
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=exit_with_parent)

    def start(self) -> None:
        self._tasks = [asyncio.create_task(self._worker()) for _ in range(self.workers)]
        self._tasks.append(asyncio.create_task(self._refresher()))
        for map_id in self.store.maps:
            self.request(map_id)

    def halt(self) -> None:
        """Stops at once: the queue's tasks cancelled, the running roadmaps' worker processes killed.

        shutdown(wait=False) alone leaves a running job to finish (up to the 60 s deadline), and the
        interpreter's exit joins it: that is how a signalled service took more than 10 s to go.
        ProcessPoolExecutor has no public way to stop its workers before Python 3.14, hence _processes.
        """
        for task in self._tasks:
            task.cancel()
        processes = list((getattr(self.pool, "_processes", None) or {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            if process.is_alive():
                process.terminate()

    async def stop(self) -> None:
        self.halt()
        await asyncio.gather(*self._tasks, return_exceptions=True)

    def request(self, map_id: str) -> None:
        if map_id not in self.pending:
            self.pending.add(map_id)
            self.queue.put_nowait(map_id)

    async def _refresher(self) -> None:
        # The paper's "periodically updated preprocessing phase": each map gets a fresh roadmap.
        while True:
            await asyncio.sleep(self.refresh_s)
            for map_id in list(self.store.maps):
                self.request(map_id)

    async def _worker(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            map_id = await self.queue.get()
            self.pending.discard(map_id)
            record = self.store.maps.get(map_id)
            if record is None:
                continue
            generation = self.store.next_generation(map_id)
            version, world, planning = record.version, record.world, dict(record.planning)
            record.computing = True
            self.running += 1
            t0 = time.perf_counter()
            try:
                payload, payload_gzip, nodes, edges, build_s = await asyncio.wait_for(loop.run_in_executor(
                    self.pool, compute_roadmap_payload, map_id, version, generation, world, planning), self.timeout_s)
            except Exception as exc:  # a failed precompute must not stop the worker; it is reported per map
                if isinstance(exc, BrokenProcessPool):  # a worker died (killed, out of memory): start afresh
                    self.pool.shutdown(wait=False, cancel_futures=True)
                    self.pool = self._new_pool()
                record.last_error = f"precompute failed: {type(exc).__name__}: {exc}"[:200]
                log.warning("map %s: %s", map_id, record.last_error)
                continue
            finally:
                record.computing = False
                self.running -= 1
            roadmap = RoadmapRecord(generation, version, payload, payload_gzip, nodes, edges, build_s)
            if self.store.store_roadmap(map_id, roadmap):
                record.last_error = None
                self.completed += 1
                log.info("map %s: roadmap %s.%s, %d nodes, %d edges, %d bytes (%d gzipped), %.3f s (%.3f s build)",
                         map_id, version, generation, nodes, edges, len(payload), len(payload_gzip), time.perf_counter() - t0, build_s)
                self._notify(map_id, roadmap)

    def subscribe(self, map_id: str) -> asyncio.Queue:
        queue: asyncio.Queue = asyncio.Queue(maxsize=8)
        self.subscribers.setdefault(map_id, set()).add(queue)
        return queue

    def unsubscribe(self, map_id: str, queue: asyncio.Queue) -> None:
        self.subscribers.get(map_id, set()).discard(queue)

    def _notify(self, map_id: str, roadmap: RoadmapRecord) -> None:
        notice = notice_of(map_id, roadmap)
        for queue in self.subscribers.get(map_id, set()):
            if queue.full():  # a subscriber that does not read loses old notices, not the service's time
                queue.get_nowait()
            queue.put_nowait(notice)


def notice_of(map_id: str, roadmap: RoadmapRecord) -> dict:
    return {"event": "roadmap", "map_id": map_id, "map_version": roadmap.map_version,
            "generation": roadmap.generation, "version": f"{roadmap.map_version}.{roadmap.generation}",
            "bytes": len(roadmap.payload), "gzip_bytes": len(roadmap.payload_gzip)}
