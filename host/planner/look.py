"""Where the weave is centred: a sensor looking along the track ahead, the heading turned with the track's bends.

The six cones, 60 degrees apart, weave +-20 degrees about the heading: they look 0-25.5 and
34.5-85.5 degrees either side of a sensor's axis and leave a band of 9 degrees at every 30
(sweep.py). With the heading fixed, as the paper drives, the bands are fixed in the world: a track
that runs 30 degrees off a sensor runs in one, and on a bend the track ahead sweeps through them
(drawn worlds 15, 52 and 70, small obstacles on a bend first echoed 0.1-0.2 m away, too close to
brake). An omnidirectional robot may turn as it drives: the heading follows the track's direction
a little ahead, so the track within the safety distance stays within the lead sensor's weave as
it does on a straight track, where this turns nothing. At the start the heading is brought, at a
moderate rate while the robot gathers speed, to the nearest sensor's alignment.
"""
from __future__ import annotations

import math

import numpy as np

# The track's direction this far ahead of the robot: on a bend of curvature k the track d ahead
# lies k * d / 2 off the robot's own direction, so within the 0.2-0.9 m that matter it stays within
# k * 0.25 m (+-26 degrees on the sharpest drawn bend, 1.8 /m) of this direction.
LOOK_AHEAD_M = 0.3
# The turn onto a sensor's alignment at the start (at most 30 degrees): slow enough to leave the
# weave (0.58 rad/s) and the bends (up to 0.9 rad/s at 0.5 m/s) within the yaw-rate limit.
ALIGN_RATE_RAD_S = 0.5


class TrackLook:
    """The heading offset, beyond the reference's own heading, that keeps a sensor looking along the
    track; built once per track (its unwrapped direction at each vertex)."""

    def __init__(self, track, heading_rad: float, sensor_angles_rad, from_offset_rad: float = 0.0):
        """track: the PathIndex followed; heading_rad: the reference's own heading; from_offset_rad:
        the offset in use now (a new track taken on the way keeps the heading where it is)."""
        s = np.asarray(track.s, dtype=float)
        _, _, nx, ny = track.frame_at(s)
        self._s = s
        self._dir = np.unwrap(np.arctan2(-nx, ny))  # the tangent, a quarter turn clockwise of the left normal
        self._slope = np.gradient(self._dir, s) if len(s) > 1 else np.zeros_like(s)
        self._length = float(s[-1])
        look0 = self._direction(0.0)
        # The sensor alignment nearest the offset in use: the start turns by at most half the spacing.
        offsets = [_wrap(look0 - heading_rad - a - from_offset_rad) + from_offset_rad for a in sensor_angles_rad]
        self._align = min(offsets, key=lambda o: abs(o - from_offset_rad)) if offsets else from_offset_rad
        self._from = from_offset_rad
        self._look0 = look0

    def _direction(self, s_track: float) -> float:
        return float(np.interp(min(s_track + LOOK_AHEAD_M, self._length), self._s, self._dir))

    def offset(self, s_track: float, t_since_start_s: float, speed_m_s: float) -> tuple[float, float]:
        """(heading offset, its rate) for the robot at s_track along the track, t_since_start_s after
        it set off, moving at speed_m_s."""
        turn = self._direction(s_track) - self._look0
        rate = 0.0
        if s_track + LOOK_AHEAD_M < self._length:
            rate = float(np.interp(s_track + LOOK_AHEAD_M, self._s, self._slope)) * speed_m_s
        gap = self._align - self._from
        done = abs(gap) <= ALIGN_RATE_RAD_S * max(t_since_start_s, 0.0)
        if done:
            return self._align + turn, rate
        step = math.copysign(ALIGN_RATE_RAD_S * max(t_since_start_s, 0.0), gap)
        return self._from + step + turn, rate + math.copysign(ALIGN_RATE_RAD_S, gap)


def _wrap(a: float) -> float:
    """The angle within (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))
