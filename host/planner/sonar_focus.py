"""Which sonars to ping while driving: the one looking along the motion every other ping.

The MCU pings one sensor at a time, 30 ms apart (crosstalk, docs/hardware.md), in the order the
host sets (SONAR_ORDER, docs/protocol.md). In turn all six, each sensor looks once every 180 ms:
0.09 m of travel at 0.5 m/s, while the weave (sweep.py) moves its cone across the direction of
motion. Avoidance uses only echoes within 75 degrees of the motion (avoidance.py), which the
sensor nearest the motion and its two neighbours cover; the other three look behind. Driving,
the order is lead, neighbour, lead, other neighbour: the lead looks every 60 ms and the
neighbours every 120 ms. At rest, or turning in place to look all round, it is all six in turn.
"""
from __future__ import annotations

import math

from host.control.base import wrap_angle

# The lead changes when the motion is this much nearer another sensor than the lead's half-way
# mark: a heading weaving across the half-way mark would otherwise change the order each pass.
LEAD_HYSTERESIS_RAD = math.radians(5.0)


class SonarFocus:
    def __init__(self, sensor_angles_rad):
        self.angles = tuple(sensor_angles_rad)
        self.all_round = tuple(range(len(self.angles)))
        self.lead: int | None = None

    def order(self, heading_rad: float, motion_rad: float | None) -> tuple[int, ...]:
        """The order for a robot at heading_rad moving towards motion_rad (None: at rest)."""
        n = len(self.angles)
        if motion_rad is None or n < 3:
            self.lead = None
            return self.all_round
        off = [abs(wrap_angle(heading_rad + a - motion_rad)) for a in self.angles]
        nearest = min(range(n), key=off.__getitem__)
        half_gap = math.pi / n
        if self.lead is None or off[self.lead] > half_gap + LEAD_HYSTERESIS_RAD:
            self.lead = nearest
        lead = self.lead
        # The lead's two neighbours by angle (the sensors need not be listed in angle order).
        others = sorted((i for i in range(n) if i != lead),
                        key=lambda i: abs(wrap_angle(self.angles[i] - self.angles[lead])))
        left, right = sorted(others[:2])
        return (lead, left, lead, right)
