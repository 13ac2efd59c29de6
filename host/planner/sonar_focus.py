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
from host.protocol.messages import all_round_order

# Another sensor takes the lead once it is this much nearer the motion than the lead (twice
# the 5 degrees past the half-way mark on an even ring): a heading weaving about that mark would
# otherwise change the order at every pass.
LEAD_SWITCH_RAD = math.radians(10.0)


class SonarFocus:
    def __init__(self, sensor_angles_rad):
        self.angles = tuple(sensor_angles_rad)
        self.all_round = all_round_order(len(self.angles))
        self.lead: int | None = None
        # The driving order of each lead: its neighbours do not change, so they are found once.
        n = len(self.angles)
        self._driving = [self._with_neighbours(lead) for lead in range(n)] if n > 2 else []

    def _with_neighbours(self, lead: int) -> tuple[int, int, int, int]:
        """Lead, its nearest neighbour anticlockwise, lead, its nearest clockwise."""
        turn = {i: wrap_angle(self.angles[i] - self.angles[lead]) for i in range(len(self.angles)) if i != lead}
        left = min((i for i in turn if turn[i] > 0), key=turn.get, default=None)
        right = max((i for i in turn if turn[i] < 0), key=turn.get, default=None)
        if left is None or right is None:  # all on one side: the two nearest
            left, right = sorted(turn, key=lambda i: abs(turn[i]))[:2]
        return (lead, left, lead, right)

    def order(self, heading_rad: float, motion_rad: float | None) -> tuple[int, ...] | None:
        """The order for a robot at heading_rad moving towards motion_rad (None: at rest); None
        when there is no sensor to order."""
        n = len(self.angles)
        if n == 0:
            return None
        if motion_rad is None or n < 3:
            self.lead = None
            return self.all_round
        off = [abs(wrap_angle(heading_rad + a - motion_rad)) for a in self.angles]
        nearest = min(range(n), key=off.__getitem__)
        if self.lead is None or off[self.lead] - off[nearest] > LEAD_SWITCH_RAD:
            self.lead = nearest
        return self._driving[self.lead]
