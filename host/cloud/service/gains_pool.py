"""The gain synthesis worker pool: spawned processes, a deadline per job, a stuck worker replaced, a small cache."""
from __future__ import annotations

import asyncio
import logging
import multiprocessing
from collections import OrderedDict

from host.cloud.service import gains_math
from host.cloud.service.worker_watchdog import exit_with_parent

log = logging.getLogger("kiwi.cloud")


class Busy(Exception):
    """Too many syntheses in flight: retry later."""


class Overdue(Exception):
    """The synthesis did not finish within the deadline; its worker was replaced."""


class GainsPool:
    def __init__(self, workers: int = 1, deadline_s: float = 8.0, max_in_flight: int = 4, cache_size: int = 64):
        self.workers, self.deadline_s, self.max_in_flight = workers, deadline_s, max_in_flight
        self.cache: OrderedDict[str, dict] = OrderedDict()
        self.cache_size = cache_size
        self.in_flight = 0
        self.completed = 0
        self.replaced = 0
        self.pool = self._new_pool()
        self._waiting: dict[asyncio.Future, object] = {}  # each job's future -> the pool it runs on

    def _new_pool(self):
        # Spawned, not forked: the service process runs an event loop and threads.
        pool = multiprocessing.get_context("spawn").Pool(self.workers, initializer=exit_with_parent)
        pool.apply_async(gains_math.warm_up)  # cvxpy's import and first solve, before anyone waits for them
        return pool

    def _replace(self, pool, loop) -> None:
        """A stuck worker: a new pool for what comes next; the jobs still waiting on the old one fail now."""
        if pool is not self.pool:
            return
        log.warning("gain synthesis took longer than %.1f s: replacing its worker", self.deadline_s)
        self.pool, self.replaced = self._new_pool(), self.replaced + 1
        for other, on in list(self._waiting.items()):
            if on is pool and not other.done():
                other.set_exception(Overdue("the gain synthesis worker was replaced; retry"))
        loop.run_in_executor(None, pool.terminate)  # terminate() joins threads: not on the event loop

    def close(self) -> None:
        """The service is stopping: every waiting request is answered now (503), the workers are killed."""
        for future in list(self._waiting):
            if not future.done():
                future.set_exception(Busy("the service is shutting down; retry"))
        self.pool.terminate()
        self.pool.join()

    def cached(self, key: str) -> dict | None:
        answer = self.cache.get(key)
        if answer is not None:
            self.cache.move_to_end(key)
        return answer

    async def compute(self, key: str, robot_dict: dict, cfg_dict: dict | None) -> dict:
        """gains_math.compute_gains in a worker; raises its errors, Busy or Overdue."""
        if self.in_flight >= self.max_in_flight:
            raise Busy(f"{self.in_flight} gain syntheses in flight already")
        loop = asyncio.get_running_loop()
        future = loop.create_future()

        def settle(setter, value):
            if not future.done():
                setter(value)

        self.in_flight += 1
        pool = self.pool
        self._waiting[future] = pool
        try:
            pool.apply_async(gains_math.compute_gains, (robot_dict, cfg_dict),
                                  callback=lambda r: loop.call_soon_threadsafe(settle, future.set_result, r),
                                  error_callback=lambda e: loop.call_soon_threadsafe(settle, future.set_exception, e))
            try:
                answer = await asyncio.wait_for(future, self.deadline_s)
            except asyncio.TimeoutError:
                self._replace(pool, loop)
                raise Overdue(f"gain synthesis took longer than {self.deadline_s:g} s") from None
        finally:
            self.in_flight -= 1
            self._waiting.pop(future, None)
        self.completed += 1
        self.cache[key] = answer
        while len(self.cache) > self.cache_size:
            self.cache.popitem(last=False)
        return answer
