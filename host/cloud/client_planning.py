"""The client's planning thread: builds planners from roadmaps, prunes edges at once, replans, publishes."""
from __future__ import annotations

import queue
import time
from collections import deque

import numpy as np

from host.cloud.client_types import LocalObstacle, Plan
from host.cloud.geometry import ObstacleSet
from host.cloud.planner import RoadmapPlanner
from host.cloud.wire import RoadmapMessage

# How often the planning thread looks at the loop's latest request and found obstacles. The loop
# does not wake it: waking a thread hands it the GIL's attention and cost the loop up to ~5 ms.
_REQUEST_POLL_S = 0.005


class PlanningWorker:
    """Owns the planner; everything reaches it through `inbox`, everything leaves as an immutable Plan."""

    def __init__(self, counters: dict):
        self.inbox: queue.SimpleQueue = queue.SimpleQueue()   # from the network thread
        self.found: deque[LocalObstacle] = deque()            # from the loop: appended, never waited on
        self.counters = counters
        self.planner: RoadmapPlanner | None = None
        self.message: RoadmapMessage | None = None
        self.local: dict[int, LocalObstacle] = {}
        self.acked: dict[int, int] = {}          # obstacle id -> the map version that includes it
        # The loop's latest (start, goal): a plain attribute it overwrites each cycle, no lock, no wake-up.
        self.request: tuple[tuple[float, float], tuple[float, float]] | None = None
        self._planned_goal: tuple[float, float] | None = None
        # replan(): the loop stores a higher number after its reports; read before the reports are taken.
        self.forced = 0
        self._forced_done = 0
        self.latest: Plan | None = None          # replaced whole, never mutated: readers need no lock
        self.edges_alive: int | None = None

    def run(self) -> None:
        while True:
            forced = self.forced
            try:
                events = [self.inbox.get(timeout=_REQUEST_POLL_S)]
            except queue.Empty:
                events = []
            while True:  # take everything queued, so a burst of sonar reports costs one replan
                try:
                    events.append(self.inbox.get_nowait())
                except queue.Empty:
                    break
            while self.found:
                events.append(("obstacle", self.found.popleft()))
            replan, found = False, []
            for event in events:
                kind = event[0]
                if kind == "stop":
                    return
                if kind == "roadmap":
                    self._install(event[1])
                    replan = True
                elif kind == "obstacle":
                    self.local[event[1].ident] = event[1]
                    found.append(event[1])
                elif kind == "acked":
                    for ident in event[1]:
                        self.acked[ident] = event[2]
            if found:
                replan |= self._block(found) > 0 or self._plan_crosses(found)
            # A new goal needs a plan; a moving start alone does not (the path still leads there).
            request = self.request
            if request is not None and (replan or request[1] != self._planned_goal or forced != self._forced_done):
                self._forced_done = forced
                self._replan(request)

    def _install(self, message: RoadmapMessage) -> None:
        planner = RoadmapPlanner(message.roadmap, ObstacleSet.from_world(message.world))
        # Obstacles already merged into this map version are part of its world; the others still count.
        for ident in [i for i, v in self.acked.items() if v <= message.map_version]:
            self.local.pop(ident, None)
            self.acked.pop(ident, None)
        self.planner, self.message = planner, message
        self._block(list(self.local.values()))
        self.edges_alive = planner.alive_edge_count

    def _block(self, obstacles: list[LocalObstacle]) -> int:
        if self.planner is None or not obstacles:
            return 0
        removed = self.planner.block(*_arrays(obstacles))
        self.counters["edges_pruned"] += removed
        self.edges_alive = self.planner.alive_edge_count
        return removed

    def _plan_crosses(self, obstacles: list[LocalObstacle]) -> bool:
        """Whether the current path passes too close to new obstacles (its hops may not be roadmap edges)."""
        plan = self.latest
        if plan is None or not plan.ok or self.planner is None:
            return False
        pts = np.array(plan.waypoints)
        local = ObstacleSet(*_arrays(obstacles), (), None)
        return not local.segments_clear(pts[:-1], pts[1:], self.planner.clearance_m).all()

    def _replan(self, request) -> None:
        if self.planner is None:
            return
        start, goal = request
        self._planned_goal = goal
        result = self.planner.query(start, goal)
        self.counters["plans"] += 1
        self.latest = Plan(result.ok, tuple(map(tuple, result.waypoints.tolist())), result.length_m, start, goal,
                           self.message.version, result.reason, result.query_s * 1e3, time.monotonic(),
                           self._forced_done)


def _arrays(obstacles: list[LocalObstacle]) -> tuple[np.ndarray, np.ndarray]:
    circles = [o.values for o in obstacles if o.kind == "circle"]
    segments = [o.values for o in obstacles if o.kind != "circle"]
    return np.array(circles, float).reshape(-1, 3), np.array(segments, float).reshape(-1, 4)
