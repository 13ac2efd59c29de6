"""Driving by hand from the page: a body twist through the kinematics and its speed limits, with a deadman."""
from __future__ import annotations

import math
import time
from types import SimpleNamespace

from host.kinematics import Kinematics, Odometry
from host.link import LinkError

DEADMAN_S = 0.3  # a twist lasts this long unless the page repeats it (it does every 0.1 s while a key is held)


class HandDrive:
    """One hand-driving session on its own link: every sample, the page's latest twist (zero once it
    is older than DEADMAN_S) as servo targets; the sonars stream as in a run. Runs in the caller's thread."""

    def __init__(self, robot, port: str, stop, on_row, pace_clock):
        self.robot, self.port, self.stop_event, self.on_row, self.pace = robot, port, stop, on_row, pace_clock
        self.kinematics = Kinematics(robot)
        self.twist = (0.0, 0.0, 0.0)
        self.twist_at = -math.inf
        self.link = self.emulator = None
        self.rows = 0
        self.saturated = 0

    def set_twist(self, vx_m_s: float, vy_m_s: float, wz_rad_s: float) -> None:
        self.twist, self.twist_at = (vx_m_s, vy_m_s, wz_rad_s), time.monotonic()

    def run(self, on_open) -> dict:
        from host.run.assemble import open_link

        self.link = link = open_link(self.port, self.robot)
        self.emulator = getattr(link.port, "emulator", None)
        on_open(SimpleNamespace(link=link, emulator=self.emulator, planner=None))
        start = self.emulator.plant.pose if self.emulator is not None else (0.0, 0.0, 0.0)
        try:
            first = link.next_sample(1.0)
            if first is None:
                raise LinkError(f"no telemetry from {link.name}")
            odometry = Odometry(self.robot, pose=start, counts=first.counts)
            t0, t = first.t_mcu_s, 0.0
            while not self.stop_event.is_set():
                sample = link.latest_sample(0.5)
                if sample is None:
                    raise LinkError(f"telemetry from {link.name} stopped")
                pose = odometry.update(sample.counts, sample.t_mcu_s)
                twist = self.twist if time.monotonic() - self.twist_at <= DEADMAN_S else (0.0, 0.0, 0.0)
                speeds, factor = self.kinematics.saturate(self.kinematics.wheel_speeds_from_body_twist(*twist))
                self.saturated += factor < 1.0
                targets = self.kinematics.targets_from_wheel_speeds(speeds)
                link.send_targets(targets)
                t = sample.t_mcu_s - t0
                row = dict(t_s=t, x_m=pose[0], y_m=pose[1], heading_rad=pose[2], ref_x_m=pose[0], ref_y_m=pose[1],
                           mode="hand", saturated=factor < 1.0,
                           sonar_sensor=sample.sonar_sensor if sample.new_sonar else None,
                           sonar_m=sample.sonar_m if sample.new_sonar else None)
                if self.emulator is not None:
                    tx, ty, tphi = self.emulator.plant.pose
                    row.update(true_x_m=tx, true_y_m=ty, true_heading_rad=tphi,
                               clearance_m=self.emulator.world.clearance(tx, ty) - self.robot.body.radius_m)
                self.rows += 1
                command = SimpleNamespace(targets=targets)
                self.on_row(row, command, tuple(c * self.robot.meters_per_count for c in sample.counts))
                self.pace(row, command, SimpleNamespace(t_s=t))
        finally:
            try:
                link.stop()
                link.next_sample(0.1)
            except (LinkError, OSError):
                pass
            summary = link.summary()
            link.close()
        result = dict(duration_s=round(t, 2), samples=self.rows, saturated=self.saturated, link=summary)
        if self.emulator is not None:
            result.update(collisions=self.emulator.collisions,
                          min_clearance_cm=round(100 * self.emulator.min_clearance_m, 1))
        return result
