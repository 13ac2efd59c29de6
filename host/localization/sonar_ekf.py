"""The robot's pose from odometry corrected by sonar echoes off a known map: an extended Kalman filter.

Encoders cannot see a wheel that creeps on the floor: the odometry of a robot whose wheels
all travel 3 % less than they turn is 3 % long in every direction, and no controller fed it
can track a path better than that (docs/control.md). Echoes off walls whose places are known
measure the pose directly. The filter's state is (x, y, heading, creep): creep is the fraction
of the odometry's travel the floor does not give, a slowly varying state, so a steady creep is
learnt rather than chased. Each step of odometry predicts; each new echo corrects, if it is
within `gate_sigmas` of what the map predicts: an echo off something the map does not hold
(an obstacle, a person) reads short and is left out. Written by hand because the model is
small and particular (a cone-shaped range against segments); numpy does the 4x4 algebra.
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

from host.localization.wall_map import WallMap

_HISTORY = 32  # odometry poses kept to place late echoes: > 0.4 s at a 15 ms period
_STEP_M, _STEP_RAD = 1e-4, 1e-4  # finite differences of the range model
# Along one ray a step of 0.1 mm or 0.1 mrad moves the range by at most ~1 mm (3 m away, 60
# degrees off the normal); more is a jump from one surface to another.
_EDGE_JUMP_M = 5e-3


class SonarLocalizer:
    def __init__(self, wall_map: WallMap, robot, cfg, pose) -> None:
        sonar = robot.sonar
        self.map = wall_map
        self.angles_rad = sonar.angles_rad
        self.mount_m, self.max_range_m = sonar.mount_radius_m, sonar.max_range_m
        self.half_cone_rad = math.radians(sonar.cone_deg) / 2.0
        self.speed_of_sound_m_s = sonar.speed_of_sound_m_s
        self.half_period_s = robot.link.telemetry_period_s / 2.0
        self.cos_max_incidence = math.cos(math.radians(cfg["localization.max_incidence_deg"]))
        self.cos_trusted_incidence = math.cos(math.radians(cfg["localization.trusted_incidence_deg"]))
        self.travel_sigma = cfg["localization.travel_sigma_m_per_sqrt_m"]
        self.heading_sigma = cfg["localization.heading_sigma_rad_per_sqrt_m"]
        self.turn_sigma = cfg["localization.turn_sigma_rad_per_sqrt_rad"]
        self.creep_sigma_per_sqrt_m = cfg["localization.creep_sigma_per_sqrt_m"]
        self.range_sigma_m = cfg["localization.range_sigma_m"]
        self.range_sigma_fraction = cfg["localization.range_sigma_fraction"]
        self.gate_sigmas = cfg["localization.gate_sigmas"]
        self.x = np.array([pose[0], pose[1], pose[2], 0.0])
        self.p = np.diag([cfg["localization.initial_sigma_m"] ** 2, cfg["localization.initial_sigma_m"] ** 2,
                          math.radians(cfg["localization.initial_sigma_deg"]) ** 2,
                          cfg["localization.initial_creep_sigma"] ** 2])
        self._odometry = deque(maxlen=_HISTORY)  # (t_s, odometry pose)
        self.used = self.rejected = self.unmapped = 0

    @property
    def pose(self) -> tuple[float, float, float]:
        return float(self.x[0]), float(self.x[1]), float(self.x[2])

    @property
    def creep(self) -> float:
        return float(self.x[3])

    def summary(self) -> dict:
        """What a run's report says of it: the echoes it took, left out by the gate, or could not
        predict, and the creep it learnt."""
        return dict(echoes_used=self.used, echoes_left_out=self.rejected, echoes_unmapped=self.unmapped,
                    creep=round(self.creep, 4))

    def predict(self, t_s: float, odometry_pose) -> tuple[float, float, float]:
        """Moves the estimate by the odometry's step since the last call; returns the pose."""
        odometry_pose = tuple(float(v) for v in odometry_pose)
        if self._odometry:
            self._step(self._odometry[-1][1], odometry_pose)
        self._odometry.append((t_s, odometry_pose))
        return self.pose

    def _step(self, before, after) -> None:
        dx, dy, dphi = after[0] - before[0], after[1] - before[1], after[2] - before[2]
        # The odometry's step in the body frame, then laid out along the estimated heading.
        mid_odo = before[2] + dphi / 2.0
        c, s = math.cos(mid_odo), math.sin(mid_odo)
        bx, by = c * dx + s * dy, -s * dx + c * dy
        x, y, phi, creep = self.x
        keep = 1.0 - creep
        mid = phi + keep * dphi / 2.0
        c, s = math.cos(mid), math.sin(mid)
        wx, wy = c * bx - s * by, s * bx + c * by
        self.x = np.array([x + keep * wx, y + keep * wy, phi + keep * dphi, creep])
        f = np.eye(4)
        f[0, 2], f[1, 2] = -keep * wy, keep * wx
        # The creep scales the step and, through the mid-step heading, turns it.
        f[0, 3] = -wx + keep * wy * dphi / 2.0
        f[1, 3] = -wy - keep * wx * dphi / 2.0
        f[2, 3] = -dphi
        # Variances grow with the distance driven and the angle turned, not with the number of
        # steps: the same robot at another telemetry period gets the same uncertainty.
        travel = math.hypot(bx, by)
        q_xy = self.travel_sigma ** 2 * travel
        q_phi = self.heading_sigma ** 2 * travel + self.turn_sigma ** 2 * abs(dphi)
        q_creep = self.creep_sigma_per_sqrt_m ** 2 * travel
        self.p = f @ self.p @ f.T + np.diag([q_xy, q_xy, q_phi, q_creep])

    def expected_range(self, pose, sensor: int) -> float | None:
        theta = pose[2] + self.angles_rad[sensor]
        sx, sy = pose[0] + self.mount_m * math.cos(theta), pose[1] + self.mount_m * math.sin(theta)
        return self.map.expected_range(sx, sy, theta, self.half_cone_rad, self.max_range_m, self.cos_max_incidence,
                                       self.cos_trusted_incidence)

    def correct(self, t_s: float, sensor: int, distance_m: float) -> bool:
        """One echo, reported in the sample stamped t_s: corrects the estimate unless the map
        cannot predict it or it falls outside the gate. Returns whether it was used."""
        if not 0 <= sensor < len(self.angles_rad):
            self.unmapped += 1
            return False
        # The echo was measured before its frame: half a telemetry period on average, and the
        # sound's flight out to the reflection.
        lag_s = self.half_period_s + distance_m / self.speed_of_sound_m_s
        then = self._pose_at(t_s - lag_s)
        h = self.expected_range(then, sensor)
        if h is None:
            self.unmapped += 1
            return False
        jac = np.zeros(4)
        for k, step in ((0, _STEP_M), (1, _STEP_M), (2, _STEP_RAD)):
            moved = list(then)
            moved[k] += step
            h_moved = self.expected_range(moved, sensor)
            # A tiny move that changes the nearest echo by more than it could along one ray is
            # on an edge between two surfaces (a corner, a pillar's rim): which one answered is
            # not known, and the slope there would open the gate to anything.
            if h_moved is None or abs(h_moved - h) > _EDGE_JUMP_M:
                self.unmapped += 1
                return False
            jac[k] = (h_moved - h) / step
        sigma = self.range_sigma_m + self.range_sigma_fraction * distance_m
        innovation = distance_m - h
        ph = self.p @ jac
        s = float(jac @ ph) + sigma * sigma
        if not innovation * innovation <= self.gate_sigmas ** 2 * s:  # a NaN is left out too
            self.rejected += 1
            return False
        gain = ph / s
        self.x = self.x + gain * innovation
        # Joseph form: stays symmetric and positive with a scalar update.
        ikh = np.eye(4) - np.outer(gain, jac)
        self.p = ikh @ self.p @ ikh.T + np.outer(gain, gain) * sigma * sigma
        self.used += 1
        return True

    def _pose_at(self, t_s: float):
        """The estimate moved back by the odometry's motion since t_s (the newest pose if none is that recent)."""
        history = self._odometry
        if not history or t_s >= history[-1][0]:
            return self.pose
        then = history[0][1]
        for i in range(len(history) - 1, 0, -1):
            if history[i - 1][0] <= t_s:
                (t0, a), (t1, b) = history[i - 1], history[i]
                w = (t_s - t0) / (t1 - t0) if t1 > t0 else 1.0
                then = tuple(a[k] + w * (b[k] - a[k]) for k in range(3))
                break
        now = history[-1][1]
        dx, dy, dphi = now[0] - then[0], now[1] - then[1], now[2] - then[2]
        x, y, phi, creep = self.x
        turn = phi - now[2]  # the estimate's frame against the odometry's
        c, s = math.cos(turn), math.sin(turn)
        keep = 1.0 - creep
        return x - keep * (c * dx - s * dy), y - keep * (s * dx + c * dy), phi - keep * dphi
