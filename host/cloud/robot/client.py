"""CloudClient: the roadmap client for the control loop, and its three threads; no call from the loop waits on anything.

    client = CloudClient("http://127.0.0.1:8000", "two_obstacles").start()
    plan = client.query((x, y), goal)         # the latest plan (maybe for an earlier query): never blocks
    client.report_obstacle(ox, oy, 0.2)       # pruned locally at once, sent to the service later
    client.status().state                     # "fresh", "stale" or "no_plan"
    client.stop()

Three daemon threads do the work (docs/cloud.md): the network thread (conditional GETs of the
roadmap, reports, backoff when the service is down), the planning thread (roadmap -> planner,
edge pruning, replanning, looking for work every 5 ms) and, optionally, the WebSocket listener
(a roadmap notice from the service wakes the network thread at once). The loop's calls only
store references, append to deques and read immutable objects: no locks, no wake-ups, no I/O.
Call them from one thread (the loop). Each attribute below has one writer, named where it is made.
"""
from __future__ import annotations

import math
import queue
import random
import threading
import time
from collections import deque

import numpy as np
from websockets.exceptions import WebSocketException
from websockets.sync.client import connect

from host.cloud.robot.client_types import FRESH, NO_PLAN, STALE, ClientStatus, LocalObstacle, Plan
from host.cloud.robot.planner import RoadmapPlanner
from host.cloud.robot.transport import HttpTransport, TransportError
from host.cloud.shared.geometry import ObstacleSet
from host.cloud.shared.wire import RoadmapMessage, WireError, decode_roadmap

_COUNTERS = ("roadmaps_accepted", "not_modified", "not_ready", "map_missing", "network", "http_error", "too_large",
             "unauthorised", "bad_ack", "refused", "refused_wrong_version", "reports_sent", "reports_dropped",
             "edges_pruned", "plans", "ws_notices")
_BATCH = 100  # the service's per-request cap on reported items
# How often the planning thread looks at the loop's latest request and found obstacles. The loop
# does not wake it: waking a thread hands it the GIL's attention and cost the loop up to ~5 ms.
_REQUEST_POLL_S = 0.005


class CloudClient:
    def __init__(self, url: str, map_id: str, token: str | None = None, *, poll_s: float = 1.0,
                 stale_after_s: float = 3.0, request_timeout_s: float = 5.0, backoff_min_s: float = 0.25,
                 backoff_max_s: float = 5.0, max_pending_reports: int = 1000, use_websocket: bool = True):
        self.url, self.map_id, self.stale_after_s = url.rstrip("/"), map_id, stale_after_s
        self.max_pending_reports = max_pending_reports
        self.counters = dict.fromkeys(_COUNTERS, 0)   # every thread counts its own keys
        self._use_websocket = use_websocket
        self._threads: list[threading.Thread] = []
        self._stopping = False                         # stop()
        # Written by the loop.
        self._next_ident = 0
        # The loop's latest (start, goal): a plain attribute it overwrites each cycle, no lock, no wake-up.
        self._request: tuple[tuple[float, float], tuple[float, float]] | None = None
        # replan(): the loop stores a higher number after its reports; read before the reports are taken.
        self._forced = 0
        self._found: deque[LocalObstacle] = deque()   # to the planning thread: appended, never waited on
        self._outbox: deque = deque()                 # to the network thread, which pops what it sent
        # The network thread's.
        self._transport = HttpTransport(self.url, token, request_timeout_s)
        self._poll_s, self._backoff_min_s, self._backoff_max_s = poll_s, backoff_min_s, backoff_max_s
        self._wake = threading.Event()                # set by the WebSocket listener and stop()
        self._etag: str | None = None
        self._version_key: tuple[int, int] | None = None
        self._map_version: int | None = None
        self._contact_at: float | None = None   # last time the service confirmed our roadmap is its latest
        self._connected = False
        self._backoff_s = 0.0
        self._jitter = random.Random()
        # The planning thread's: everything reaches it through `_inbox` (from the network thread)
        # and `_found`, everything leaves as an immutable Plan.
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self._planner: RoadmapPlanner | None = None
        self._message: RoadmapMessage | None = None
        self._local: dict[int, LocalObstacle] = {}
        self._acked: dict[int, int] = {}          # obstacle id -> the map version that includes it
        self._planned_goal: tuple[float, float] | None = None
        self._forced_done = 0
        self._latest: Plan | None = None          # replaced whole, never mutated: readers need no lock
        self._edges_alive: int | None = None
        # The WebSocket listener's (optional: without it the network thread still polls; with it new
        # roadmaps arrive within a round trip).
        self._ws_url = self.url.replace("http://", "ws://", 1).replace("https://", "wss://", 1) + \
            f"/v1/maps/{map_id}/updates"
        self._ws_headers = {"authorization": f"Bearer {token}"} if token else {}

    # -- lifecycle (not from the loop) ---------------------------------------------------------------

    def start(self) -> "CloudClient":
        targets = [("plan", self._run_planning), ("net", self._run_network)]
        if self._use_websocket:
            targets.append(("ws", self._run_updates))
        self._threads = [threading.Thread(target=t, name=f"kiwi-cloud-{n}", daemon=True) for n, t in targets]
        for thread in self._threads:
            thread.start()
        return self

    def stop(self, timeout_s: float = 6.0) -> None:
        self._stopping = True
        self._wake.set()
        self._inbox.put(("stop",))
        for thread in self._threads:
            thread.join(timeout_s)
        self._transport.close()

    def __enter__(self) -> "CloudClient":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- calls for the control loop: O(1), no locks, no I/O --------------------------------------------

    def latest_plan(self) -> Plan | None:
        return self._latest

    def query(self, start, goal) -> Plan | None:
        """Asks for a path from start to goal (x_m, y_m); returns the latest plan, which may be older.

        Call it every cycle with the robot's position: a new goal is planned within ~5 ms plus the
        query time; an unchanged goal is replanned (from the then current start) only when a new
        roadmap or obstacle makes it necessary.
        """
        request = ((float(start[0]), float(start[1])), (float(goal[0]), float(goal[1])))
        if not all(math.isfinite(v) for point in request for v in point):
            raise ValueError(f"query({start}, {goal}): coordinates must be finite")
        self._request = request  # one reference store: atomic, and nothing waits on it
        return self._latest

    def replan(self, start, goal) -> int:
        """Asks for a fresh plan from start (a stopped robot's repair); returns the number that the
        answer's Plan.request_id reaches. Everything reported before this call is in that plan."""
        self.query(start, goal)
        self._forced += 1
        return self._forced

    def wait_for_plan(self, start, goal, timeout_s: float) -> Plan | None:
        """Not for the loop: asks and waits up to timeout_s for a plan to this goal."""
        self.query(start, goal)
        deadline = time.monotonic() + timeout_s
        target = ((float(start[0]), float(start[1])), (float(goal[0]), float(goal[1])))
        while time.monotonic() < deadline:
            plan = self._latest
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
        self._found.append(obstacle)
        outbox = self._outbox
        if len(outbox) >= self.max_pending_reports:  # service away for long: the oldest news goes first
            outbox.popleft()
            self.counters["reports_dropped"] += 1
        outbox.append(obstacle)

    def status(self) -> ClientStatus:
        contact = self._contact_at
        age = None if contact is None else time.monotonic() - contact
        if self._message is None:
            state = NO_PLAN
        else:
            state = FRESH if age is not None and age <= self.stale_after_s else STALE
        message = self._message
        return ClientStatus(state, self._connected, None if message is None else message.version, self._map_version,
                            age, self._backoff_s, len(self._outbox), self._edges_alive, dict(self.counters))

    # -- the network thread: polls the roadmap (conditional GET), sends reports, backs off when down --

    def _run_network(self) -> None:
        while not self._stopping:
            try:
                self._send_reports()
                self._poll()
                self._connected, self._backoff_s = True, 0.0
                wait = self._poll_s
            except TransportError as exc:
                self._connected = False
                self.counters[exc.reason if exc.reason in self.counters else "network"] += 1
                self._backoff_s = min(self._backoff_max_s, max(self._backoff_min_s, 2.0 * self._backoff_s))
                wait = self._backoff_s * self._jitter.uniform(0.8, 1.2)  # robots do not return in lockstep
            self._wake.wait(wait)
            self._wake.clear()

    def _send_reports(self) -> None:
        while self._outbox:
            batch = [self._outbox[i] for i in range(min(_BATCH, len(self._outbox)))]
            circles = [dict(zip(("x_m", "y_m", "radius_m"), o.values)) for o in batch if o.kind == "circle"]
            segments = [dict(zip(("x1_m", "y1_m", "x2_m", "y2_m"), o.values)) for o in batch if o.kind == "segment"]
            ack = self._transport.post_obstacles(self.map_id, circles, segments)
            for _ in batch:
                self._outbox.popleft()
            self.counters["reports_sent"] += len(batch)
            self._map_version = max(self._map_version or 0, ack["map_version"])
            self._inbox.put(("acked", [o.ident for o in batch], ack["map_version"]))

    def _poll(self) -> None:
        fetched = self._transport.fetch_roadmap(self.map_id, self._etag if self._version_key else None)
        if fetched.status == 304:
            self.counters["not_modified"] += 1
            self._contact_at = time.monotonic()
        elif fetched.status == 503:
            self.counters["not_ready"] += 1
        elif fetched.status == 404:
            self.counters["map_missing"] += 1
        else:
            self._accept(fetched.body, fetched.etag)

    def _accept(self, body: bytes, etag: str | None) -> None:
        try:
            message = decode_roadmap(body, self.map_id)
        except WireError as exc:
            self.counters["refused"] += 1
            self.counters[f"refused_{exc.reason}"] = self.counters.get(f"refused_{exc.reason}", 0) + 1
            return
        if self._version_key is not None and message.version_key < self._version_key:
            # Older than what we hold (a rolled-back or confused service): never go backwards.
            self.counters["refused"] += 1
            self.counters["refused_wrong_version"] += 1
            return
        self._contact_at = time.monotonic()
        if message.version_key == self._version_key:
            self.counters["not_modified"] += 1
            return
        self._version_key, self._etag = message.version_key, etag
        self._map_version = max(self._map_version or 0, message.map_version)
        self.counters["roadmaps_accepted"] += 1
        self._inbox.put(("roadmap", message))

    # -- the planning thread: builds planners from roadmaps, prunes edges at once, replans, publishes --

    def _run_planning(self) -> None:
        while True:
            forced = self._forced
            try:
                events = [self._inbox.get(timeout=_REQUEST_POLL_S)]
            except queue.Empty:
                events = []
            while True:  # take everything queued, so a burst of sonar reports costs one replan
                try:
                    events.append(self._inbox.get_nowait())
                except queue.Empty:
                    break
            while self._found:
                events.append(("obstacle", self._found.popleft()))
            replan, found = False, []
            for event in events:
                kind = event[0]
                if kind == "stop":
                    return
                if kind == "roadmap":
                    self._install(event[1])
                    replan = True
                elif kind == "obstacle":
                    self._local[event[1].ident] = event[1]
                    found.append(event[1])
                elif kind == "acked":
                    for ident in event[1]:
                        self._acked[ident] = event[2]
            if found:
                replan |= self._block(found) > 0 or self._plan_crosses(found)
            # A new goal needs a plan; a moving start alone does not (the path still leads there).
            request = self._request
            if request is not None and (replan or request[1] != self._planned_goal or forced != self._forced_done):
                self._forced_done = forced
                self._plan(request)

    def _install(self, message: RoadmapMessage) -> None:
        planner = RoadmapPlanner(message.roadmap, ObstacleSet.from_world(message.world))
        # Obstacles already merged into this map version are part of its world; the others still count.
        for ident in [i for i, v in self._acked.items() if v <= message.map_version]:
            self._local.pop(ident, None)
            self._acked.pop(ident, None)
        self._planner, self._message = planner, message
        self._block(list(self._local.values()))
        self._edges_alive = planner.alive_edge_count

    def _block(self, obstacles: list[LocalObstacle]) -> int:
        if self._planner is None or not obstacles:
            return 0
        removed = self._planner.block(*_arrays(obstacles))
        self.counters["edges_pruned"] += removed
        self._edges_alive = self._planner.alive_edge_count
        return removed

    def _plan_crosses(self, obstacles: list[LocalObstacle]) -> bool:
        """Whether the current path passes too close to new obstacles (its hops may not be roadmap edges)."""
        plan = self._latest
        if plan is None or not plan.ok or self._planner is None:
            return False
        pts = np.array(plan.waypoints)
        local = ObstacleSet(*_arrays(obstacles), (), None)
        return not local.segments_clear(pts[:-1], pts[1:], self._planner.clearance_m).all()

    def _plan(self, request) -> None:
        if self._planner is None:
            return
        start, goal = request
        self._planned_goal = goal
        result = self._planner.query(start, goal)
        self.counters["plans"] += 1
        self._latest = Plan(result.ok, tuple(map(tuple, result.waypoints.tolist())), result.length_m, start, goal,
                            self._message.version, result.reason, result.query_s * 1e3, time.monotonic(),
                            self._forced_done)

    # -- the WebSocket listener: a roadmap notice from the service wakes the network thread at once --

    def _run_updates(self) -> None:
        backoff_s = 0.5
        while not self._stopping:
            try:
                with connect(self._ws_url, additional_headers=self._ws_headers, open_timeout=3.0, close_timeout=1.0,
                             max_size=64 * 1024) as ws:
                    while not self._stopping:
                        try:
                            ws.recv(timeout=0.5)
                        except TimeoutError:
                            continue
                        # Only a notice resets the backoff: a refused token is an accept and a close 1008.
                        backoff_s = 0.5
                        self.counters["ws_notices"] += 1
                        self._wake.set()
            except (OSError, WebSocketException, TimeoutError):
                pass
            # Sleep in short steps so stop() is not held up by a long backoff.
            until = time.monotonic() + backoff_s
            while not self._stopping and time.monotonic() < until:
                time.sleep(0.1)
            backoff_s = min(5.0, backoff_s * 2)


def _arrays(obstacles: list[LocalObstacle]) -> tuple[np.ndarray, np.ndarray]:
    circles = [o.values for o in obstacles if o.kind == "circle"]
    segments = [o.values for o in obstacles if o.kind != "circle"]
    return np.array(circles, float).reshape(-1, 3), np.array(segments, float).reshape(-1, 4)
