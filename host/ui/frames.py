"""What the page sees of a run, as plain JSON-ready dicts: one frame of the live view, the planner's events."""
from __future__ import annotations

import math
import time
from collections import deque

from host.kinematics import Kinematics

DETOUR_POINTS = 120  # a detour's path is sent thinned to about this many points
# A wheel's measured speed is its travel over this long: one encoder count (3.3 mm) in a 15 ms cycle
# is 0.22 m/s, over 0.2 s it is 0.017 m/s.
SPEED_WINDOW_S = 0.2


def _r(x, digits: int = 4):
    return None if x is None or not math.isfinite(x) else round(x, digits)


def event_dict(event) -> dict:
    return dict(t_s=round(event.t_s, 3), kind=event.kind, detail=event.detail, source="planner")


class FrameBuilder:
    """Built in the loop's thread (reading the session's objects there is safe); the server only
    ever reads the finished dict."""

    def __init__(self, robot, run_id: int):
        self.robot, self.run_id = robot, run_id
        self.kinematics = Kinematics(robot)
        n = len(robot.sonar.angles_rad)
        self.ranges = [None] * n  # latest range per sensor, metres (None: no echo)
        self.range_t = [None] * n
        self.session = None
        self.seq = 0
        self._detour_of = None
        self._detour = None
        self._travels = deque()  # (t, wheel travel) of the frames of the last SPEED_WINDOW_S

    def attach(self, session) -> None:
        self.session = session

    def observe(self, row) -> None:
        """Every sample: the sonar reading it carries, if new."""
        sensor = row.get("sonar_sensor")
        if sensor is not None and 0 <= sensor < len(self.ranges):
            self.ranges[sensor] = row.get("sonar_m")
            self.range_t[sensor] = row["t_s"]

    def _detour_points(self, planner):
        if planner is None or planner.mode != "detour":
            return None
        path = getattr(planner, "planned_path", None)
        if path is None:
            return None
        if path is not self._detour_of:
            step = max(1, len(path) // DETOUR_POINTS)
            self._detour_of, self._detour = path, [(_r(x, 3), _r(y, 3)) for x, y in path[::step]] + [
                (_r(path[-1][0], 3), _r(path[-1][1], 3))]
        return self._detour

    def _measured(self, t: float, travel) -> list | None:
        """Each wheel's speed from its encoder over the last SPEED_WINDOW_S (m/s), None at first."""
        history = self._travels
        history.append((t, tuple(travel)))
        while len(history) > 2 and t - history[1][0] >= SPEED_WINDOW_S:
            history.popleft()
        t0, first = history[0]
        if t - t0 < SPEED_WINDOW_S / 2:
            return None
        return [_r((b - a) / (t - t0), 3) for a, b in zip(first, travel)]

    def frame(self, row, command, state: str, n_events: int, travel=None) -> dict:
        self.seq += 1
        session = self.session
        planner = session.planner if session is not None else None
        link = session.link if session is not None else None
        t = row["t_s"]
        pose = (row["x_m"], row["y_m"], row["heading_rad"])
        odometry = (row.get("odometry_x_m", pose[0]), row.get("odometry_y_m", pose[1]),
                    row.get("odometry_heading_rad", pose[2]))
        truth = (row["true_x_m"], row["true_y_m"], row["true_heading_rad"]) if "true_x_m" in row else None
        speeds = self.kinematics.wheel_speeds_from_targets(command.targets)
        frame = dict(type="frame", run=self.run_id, seq=self.seq, wall_s=round(time.time(), 3), t_s=round(t, 3),
                     state=state, mode=row.get("mode", "track"), events=n_events,
                     odometry=[_r(v) for v in odometry],
                     localized=[_r(v) for v in pose] if "odometry_x_m" in row else None,
                     truth=[_r(v) for v in truth] if truth else None,
                     reference=[_r(row["ref_x_m"]), _r(row["ref_y_m"])],
                     targets=list(command.targets), wheel_speeds_m_s=[_r(float(v), 3) for v in speeds],
                     measured_wheel_speeds_m_s=None if travel is None else self._measured(t, travel),
                     saturated=bool(row.get("saturated")),
                     sonar=[dict(range_m=_r(r, 3), age_s=None if rt is None else _r(t - rt, 2))
                            for r, rt in zip(self.ranges, self.range_t)],
                     clearance_m=_r(row.get("clearance_m"), 3))
        if planner is not None:
            frame.update(detour=self._detour_points(planner),
                         obstacles=[[_r(o.x_m, 3), _r(o.y_m, 3), _r(o.radius_m, 3)] for o in list(planner.obstacles)],
                         stopped=planner.stopped)
        if link is not None:
            stats, counters = link.stats, link.decoder.counters
            latency = stats.latencies_s[-1] if stats.latencies_s else None
            frame["link"] = dict(latency_ms=_r(None if latency is None else 1e3 * latency, 1),
                                 lost_states=stats.lost_states, lost_frames=counters.lost_frames,
                                 crc_errors=counters.crc_errors, states=stats.states,
                                 rejected_states=stats.rejected_states)
        if session is not None and session.emulator is not None:
            frame["collisions"] = session.emulator.collisions
        return frame
