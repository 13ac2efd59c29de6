"""Planning a detour: its shape from where the robot is, its speed profile, the next obstacle on it."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from host.planner.detour import STEP_M, detour_lateral
from host.planner.obstacles import Obstacle
from host.planner.path_geometry import PathIndex
from host.planner.trajectory import from_path

WIDEN_M = 0.02  # a detour is re-planned wider when its obstacle turns out to need this much more
ENDS_BESIDE_M = 0.03  # a detour that ends further than this off the track's end does not rejoin it
# The robot's centre stays out of the obstacle's estimated disc grown by its radius and this part of
# the margin (the abeam offset keeps all of it, and the estimates' uncertainty): the whole margin
# lengthens the paper's detours past its 11 s (11.05-11.08 s in two of six nominal runs).
KEEP_OUT_MARGIN_FRACTION = 0.25
# A robot whose wheels have once been at their limit in the run (the reference's clock slowed:
# a weak motor) keeps this part instead. It lags its reference and has no headroom to catch up
# sideways, so it comes down behind an obstacle closer than planned; it cannot keep the track's
# time anyway. On the paper's track the nominal robot never reaches its limit.
LIMITED_KEEP_OUT_MARGIN_FRACTION = 0.5
# Below this rate the reference's clock is slowed by the wheels (governor.py): they have no
# headroom to catch up with a reference that steps sideways.
AT_LIMIT_RATE = 0.98


@dataclass
class AvoidanceEvent:
    t_s: float
    kind: str  # "detour", "widen", "chain", "rejoined", "stop", "swept", "retrack"
    detail: dict = field(default_factory=dict)


class DetourPlanning:
    """The AvoidancePlanner's detour methods (a mixin: they use its track, reference, corridor
    queries and state)."""

    def _next_obstacle(self, t: float, pose) -> bool:
        """On a detour, at each reading: a known obstacle other than the one being passed that
        reaches into the detour's corridor is dealt with now, whether or not it echoes again.
        With room to start a detour after the rejoin, it waits for the rejoin; without, on the
        same side it joins the detour under way, on the other a detour of its own starts from
        here, or, too close to the one being passed to go between them, the detour under way
        widens to pass it on its side too. True if re-planned."""
        s_robot = self.current.progress(pose)
        for o in self.obstacles:
            if any(o is p for p in self._planned_for) or not self._reaches(o, s_robot):
                continue
            ref = self.reference(t)
            motion = math.atan2(ref.vy_m_s, ref.vx_m_s)
            self._heading = pose[2]
            # Room to rejoin before it: the rejoin plans its own detour (merged, the robot would
            # stay off the track between the two), however few its echoes (a single far echo,
            # up to 0.2 m aside in its cone, once had a detour merged around where the obstacle
            # was not: disturbed random worlds 90 and 160 then passed the real one too close).
            s_near = self.track.locate((o.x_m, o.y_m))[0] - o.radius_m
            room = s_near - self._offsets[-1][0] >= self.r_robot + self.stop_distance
            if self._choose_side(o, motion) == self._side:
                if room:
                    continue
                self._plan_detour(t, pose, o, motion, keep_side=True, merge=True)
                return True
            passing = self._avoiding
            # Too close to the one being passed for the robot to go between: no slalom, which
            # would cross it. Where the two discs overlap it is most often the same obstacle, its
            # far echoes taken for another: left alone. Otherwise the detour under way is widened
            # to pass this one on its side too (waiting for room to slalom, random world 180
            # under the disturbances drove into the second obstacle).
            apart = (math.inf if passing is None else
                     math.dist((o.x_m, o.y_m), (passing.x_m, passing.y_m)) - o.radius_m - passing.radius_m)
            if apart < 2 * (self.r_robot + self.margin):
                if apart <= 0.0 or room or len(o.points) < 2:
                    continue
                self._plan_detour(t, pose, o, motion, keep_side=True, merge=True)
                return True
            # The other side: a slalom, once the robot is abeam the obstacle it is passing.
            s_here = self.track.locate((pose[0], pose[1]), window=60)[0]
            if len(o.points) < 2 or (passing is not None
                                     and s_here < self.track.locate((passing.x_m, passing.y_m))[0]):
                continue
            if not room:
                self._plan_detour(t, pose, o, motion)
                return True
        return False

    def _plan_detour(self, t: float, pose, obstacle: Obstacle, motion: float, keep_side: bool = False,
                     merge: bool = False, at_least_m: float = 0.0) -> None:
        """A detour around `obstacle` from where the robot is. keep_side: a widening (or, with
        merge, the next obstacle on the same side: the detour under way is kept where it is wider).
        at_least_m: the least offset beside the obstacle."""
        self._heading = pose[2]
        side = self._side if keep_side else self._choose_side(obstacle, motion)
        track = self.track
        # From where the robot is, not where the reference is: a robot that lags (saturated wheels)
        # would otherwise cut the corner towards the obstacle.
        ref = self.reference(t)
        s_robot, n_robot = track.locate((pose[0], pose[1]), window=60)
        s_ref, n_ref = track.locate((ref.x_m, ref.y_m), window=60)
        s_start = min(s_robot, s_ref)
        s_obs, lat_obs = track.locate((obstacle.x_m, obstacle.y_m))
        s_end = min(track.length_m, s_obs + obstacle.radius_m + self.rejoin)
        if s_end - s_start < 2 * STEP_M:
            self._stop(t, pose, "no room to detour before the end of the track")
            return
        need = self._need(obstacle, side)
        if need < WIDEN_M:
            return  # it clears the corridor after all (a wall beside the path)
        if keep_side and obstacle is self._avoiding:
            # An estimate that grew once tends to grow again as the robot closes in: widen by
            # as much again, so the robot is not always one re-plan behind.
            need = max(need + (need - self._planned_need), self._planned_need + WIDEN_M)
        need = max(need, at_least_m)
        if need > self.max_offset:
            self._stop(t, pose, f"detour blocked: round the obstacle at ({obstacle.x_m:.2f}, {obstacle.y_m:.2f}) it "
                                f"would leave the track by {need:.3f} m, more than avoidance.max_offset_m = "
                                f"{self.max_offset:g} m")
            return
        n_here = side * n_robot
        keep_out = LIMITED_KEEP_OUT_MARGIN_FRACTION if self.wheels_limited else KEEP_OUT_MARGIN_FRACTION
        keep_clear = (s_obs, side * lat_obs, obstacle.radius_m + self.r_robot + self.margin * keep_out)
        passing = self._avoiding
        keep_below = None
        if passing is not None and passing is not obstacle and side != self._side and self.mode == "detour":
            # A slalom from beside the obstacle being passed: the path crosses over only beyond it.
            s_p, lat_p = track.locate((passing.x_m, passing.y_m))
            # Its echoes stop the robot within half the margin (_beside): the path keeps outside that.
            keep_below = (s_p, side * lat_p, passing.radius_m + self.r_robot + self.margin / 2)
        offsets = detour_lateral(s_start, s_end, s_obs, need, s_obs - obstacle.radius_m - self.safety - self.mount,
                                 n_here, widening=keep_side, previous=self._offsets if merge else None,
                                 keep_clear=keep_clear, n_reference=side * n_ref,
                                 blend_jump=self.clock_rate < AT_LIMIT_RATE, s_end_max=track.length_m,
                                 keep_below=keep_below)
        s_end = offsets[-1][0]
        self._offsets = offsets
        # Held up by the keep-out to the very end of the track: the detour cannot come back to
        # it, and the robot would end beside the end rather than at it.
        beside = offsets[-1][1]
        self._ends_beside = None if beside <= ENDS_BESIDE_M else (
            f"the end of the track is within the keep-out of the obstacle at ({obstacle.x_m:.2f}, "
            f"{obstacle.y_m:.2f}): its detour ends {beside:.2f} m beside it")
        grid, lateral = np.array(offsets).T
        points = track.points_at(grid, side * lateral)
        # The rest of the track keeps its own points (a straight track needs few).
        rest = [track.point_at(s_end, 0.0)] + [p for p, si in zip(track.points, track.s) if si > s_end + STEP_M]
        detour = points + rest[1:]
        # Its speed profile is made in the next cycle (_finish_plan): the two halves of the work
        # each fit well inside a cycle's budget; the robot keeps its reference 15 ms longer.
        self._pending, self.planned_path = (detour, len(points)), detour
        self.mode = "detour"
        self._avoiding, self._side, self._planned_need = obstacle, side, need
        if not any(obstacle is p for p in self._planned_for):
            self._planned_for.append(obstacle)
        self.events.append(AvoidanceEvent(t, "chain" if merge else "widen" if keep_side else "detour", dict(
            obstacle=(round(obstacle.x_m, 3), round(obstacle.y_m, 3), round(obstacle.radius_m, 3)),
            side="left" if side > 0 else "right", lateral_offset_m=round(need, 3),
            along_axis_m=round((s_end - s_start) / 2, 3))))

    def _beside(self, lateral: float, s_hit: float, s_robot: float) -> bool:
        """An echo on the detour itself, ahead within the safety distance and before its end."""
        return (abs(lateral) < self.r_robot + self.margin / 2 and s_hit - s_robot < self.safety + self.mount
                and s_hit < self._detour_end_s)

    def _finish_plan(self, t: float) -> None:
        detour, n_points = self._pending
        self._pending = None
        ref = self.reference(t)
        trajectory = from_path("detour", detour, self.cruise, self.accel,
                               start_speed_m_s=math.hypot(ref.vx_m_s, ref.vy_m_s))
        index = PathIndex(detour)
        self._set_reference(trajectory, t, index)
        self._detour_end_s = index.s[n_points - 1]  # where the detour's last point meets the track

