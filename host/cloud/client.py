"""CloudClient: the robot's side of the cloud, for the control loop; no call from the loop waits on anything.

    client = CloudClient("http://127.0.0.1:8000", "two_obstacles").start()
    plan = client.query((x, y), goal)         # the latest plan (maybe for an earlier query): never blocks
    client.report_obstacle(ox, oy, 0.2)       # pruned locally at once, sent to the service later
    client.status().state                     # "fresh", "stale" or "no_plan"
    client.stop()

Two threads do the work: the network thread (polling, reports, backoff; docs/cloud.md) and the
planning thread (roadmap -> planner, edge pruning, replanning, looking for work every 5 ms). The
loop's calls only store references, append to deques and read immutable objects: no locks, no
wake-ups, no I/O. Call them from one thread (the loop).
"""
from __future__ import annotations

import math
import threading
import time

from host.cloud.client_network import NetworkWorker
from host.cloud.client_planning import PlanningWorker
from host.cloud.client_types import FRESH, NO_PLAN, STALE, ClientStatus, LocalObstacle, Plan
from host.cloud.client_updates import UpdateListener
from host.cloud.transport import HttpTransport

_COUNTERS = ("roadmaps_accepted", "not_modified", "not_ready", "map_missing", "network", "http_error", "too_large",
             "unauthorised", "bad_ack", "refused", "refused_wrong_version", "reports_sent", "reports_dropped",
             "edges_pruned", "plans", "ws_notices")


class CloudClient:
    def __init__(self, url: str, map_id: str, token: str | None = None, *, poll_s: float = 1.0,
                 stale_after_s: float = 3.0, request_timeout_s: float = 5.0, backoff_min_s: float = 0.25,
                 backoff_max_s: float = 5.0, max_pending_reports: int = 1000, use_websocket: bool = True):
        self.url, self.map_id, self.stale_after_s = url.rstrip("/"), map_id, stale_after_s
        self.max_pending_reports = max_pending_reports
        self.counters = dict.fromkeys(_COUNTERS, 0)
        self._planning = PlanningWorker(self.counters)
        self._network = NetworkWorker(HttpTransport(self.url, token, request_timeout_s), map_id, self._planning,
                                      self.counters, poll_s, backoff_min_s, backoff_max_s)
        self._updates = UpdateListener(self.url, map_id, token, self._network.wake, self.counters) \
            if use_websocket else None
        self._threads: list[threading.Thread] = []
        self._next_ident = 0

    # -- lifecycle (not from the loop) ---------------------------------------------------------------

    def start(self) -> "CloudClient":
        targets = [("plan", self._planning.run), ("net", self._network.run)]
        if self._updates is not None:
            targets.append(("ws", self._updates.run))
        self._threads = [threading.Thread(target=t, name=f"kiwi-cloud-{n}", daemon=True) for n, t in targets]
        for thread in self._threads:
            thread.start()
        return self

    def stop(self, timeout_s: float = 6.0) -> None:
        self._network.stopping = True
        self._network.wake.set()
        if self._updates is not None:
            self._updates.stopping = True
        self._planning.inbox.put(("stop",))
        for thread in self._threads:
            thread.join(timeout_s)
        self._network.transport.close()

    def __enter__(self) -> "CloudClient":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- calls for the control loop: O(1), no locks, no I/O --------------------------------------------

    def latest_plan(self) -> Plan | None:
        return self._planning.latest

    def query(self, start, goal) -> Plan | None:
        """Asks for a path from start to goal (x_m, y_m); returns the latest plan, which may be older.

        Call it every cycle with the robot's position: a new goal is planned within ~5 ms plus the
        query time; an unchanged goal is replanned (from the then current start) only when a new
        roadmap or obstacle makes it necessary.
        """
        request = ((float(start[0]), float(start[1])), (float(goal[0]), float(goal[1])))
        if not all(math.isfinite(v) for point in request for v in point):
            raise ValueError(f"query({start}, {goal}): coordinates must be finite")
        self._planning.request = request  # one reference store: atomic, and nothing waits on it
        return self._planning.latest

    def replan(self, start, goal) -> int:
        """Asks for a fresh plan from start (a stopped robot's repair); returns the number that the
        answer's Plan.request_id reaches. Everything reported before this call is in that plan."""
        self.query(start, goal)
        self._planning.forced += 1
        return self._planning.forced

    def wait_for_plan(self, start, goal, timeout_s: float) -> Plan | None:
        """Not for the loop: asks and waits up to timeout_s for a plan to this goal."""
        self.query(start, goal)
        deadline = time.monotonic() + timeout_s
        target = ((float(start[0]), float(start[1])), (float(goal[0]), float(goal[1])))
        while time.monotonic() < deadline:
            plan = self._planning.latest
            if plan is not None and plan.goal == target[1]:
                return plan
            time.sleep(0.005)
        return None

    def report_obstacle(self, x_m: float, y_m: float, radius_m: float) -> None:
        """A round obstacle the sonars found: its edges are pruned at once and the service is told."""
        self._report("circle", (float(x_m), float(y_m), float(radius_m)))

    def report_segment(self, x1_m: float, y1_m: float, x2_m: float, y2_m: float) -> None:
        """A straight obstacle (a wall face seen along several pings)."""
        self._report("segment", (float(x1_m), float(y1_m), float(x2_m), float(y2_m)))

    def report_points(self, points, radius_m: float = 0.05) -> None:
        """Sonar echo points, each reported as a small disc of radius_m."""
        for x, y in points:
            self.report_obstacle(x, y, radius_m)

    def _report(self, kind: str, values: tuple[float, ...]) -> None:
        if not all(math.isfinite(v) for v in values) or (kind == "circle" and not 0.01 <= values[2] <= 2.0):
            raise ValueError(f"report_{kind}{values}: coordinates must be finite and the radius 0.01-2 m")
        self._next_ident += 1
        obstacle = LocalObstacle(self._next_ident, kind, values)
        self._planning.found.append(obstacle)
        outbox = self._network.outbox
        if len(outbox) >= self.max_pending_reports:  # service away for long: the oldest news goes first
            outbox.popleft()
            self.counters["reports_dropped"] += 1
        outbox.append(obstacle)

    def status(self) -> ClientStatus:
        net, planning = self._network, self._planning
        contact = net.contact_at
        age = None if contact is None else time.monotonic() - contact
        if planning.message is None:
            state = NO_PLAN
        else:
            state = FRESH if age is not None and age <= self.stale_after_s else STALE
        message = planning.message
        return ClientStatus(state, net.connected, None if message is None else message.version, net.map_version,
                            age, net.backoff_s, len(net.outbox), planning.edges_alive, dict(self.counters))
