"""Where the weave is centred at the start: a sensor aligned with the way the track leaves.

The six cones, 60 degrees apart, weave +-20 degrees about the heading: they look 0-25.5 and
34.5-85.5 degrees either side of a sensor's axis and leave a band of 9 degrees at every 30
(sweep.py). The heading is fixed, as the paper drives, so the bands are fixed in the world: a
drawn track that leaves 30 degrees off a sensor runs straight down one, and a small obstacle in it
was first echoed 0.1-0.2 m away, too close to brake (drawn worlds 15 and 78). An omnidirectional
robot may turn as it drives: as it gathers speed the heading is brought, at a moderate rate, to
where the nearest sensor looks along the track a little ahead, and held there, so the corridor
ahead lies in the lead sensor's weave as on the paper's straight track, where this turns nothing.
"""
from __future__ import annotations

import math


LOOK_AHEAD_M = 0.3  # the track's direction this far from its start (a drawn start wobbles)
# The turn onto the alignment (at most 30 degrees): slow enough to leave the weave (0.58 rad/s)
# and the track's bends (up to 0.9 rad/s at 0.5 m/s) within the yaw-rate limit of 1.5 rad/s.
ALIGN_RATE_RAD_S = 0.5


class TrackLook:
    """The heading offset, beyond the reference's own heading, that aligns a sensor with the track."""

    def __init__(self, track, heading_rad: float, sensor_angles_rad, from_offset_rad: float = 0.0):
        """track: the PathIndex followed; heading_rad: the reference's own heading; from_offset_rad:
        the offset in use now (a new track taken on the way turns from where the heading is)."""
        x, y = track.point_at(min(LOOK_AHEAD_M, track.length_m), 0.0)
        x0, y0 = track.points[0]
        look = math.atan2(y - y0, x - x0) if (x, y) != (x0, y0) else heading_rad
        # The sensor alignment nearest the offset in use: the robot turns by at most half the spacing.
        offsets = [_wrap(look - heading_rad - a - from_offset_rad) + from_offset_rad for a in sensor_angles_rad]
        self._align = min(offsets, key=lambda o: abs(o - from_offset_rad)) if offsets else from_offset_rad
        self._from = from_offset_rad

    def offset(self, t_since_start_s: float) -> tuple[float, float]:
        """(heading offset, its rate) t_since_start_s after the robot set off on the track."""
        gap = self._align - self._from
        turned = ALIGN_RATE_RAD_S * max(t_since_start_s, 0.0)
        if abs(gap) <= turned:
            return self._align, 0.0
        return self._from + math.copysign(turned, gap), math.copysign(ALIGN_RATE_RAD_S, gap)


def _wrap(a: float) -> float:
    """The angle within (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))
