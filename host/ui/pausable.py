"""The avoidance planner with a pause: its time stands still while paused, so the robot holds and then goes on."""
from __future__ import annotations

import math

from host.control.base import RefPoint
from host.planner.avoidance import AvoidancePlanner


class PausablePlanner(AvoidancePlanner):
    """AvoidancePlanner on its own clock: `paused` (set from any thread) freezes it at the instant
    the loop next sees it; the reference then holds that point with no velocity, and a resume
    carries on from it. Every call comes from the loop thread; only the flag crosses threads."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.paused = False  # wanted, from the page
        self._held_at: float | None = None  # the loop's time at which the pause took hold
        self._offset_s = 0.0  # the time spent paused so far
        self._last_t = 0.0  # the latest loop time seen
        self._inside = False  # within update(): the planner's own calls of reference() are on its time already

    def _local(self, t: float) -> float:
        self._last_t = max(self._last_t, t)
        if self.paused and self._held_at is None:
            self._held_at = t
        elif not self.paused and self._held_at is not None:
            self._offset_s += t - self._held_at
            self._held_at = None
        return (t if self._held_at is None else self._held_at) - self._offset_s

    @property
    def held_s(self) -> float:
        """The time spent paused so far, the pause under way included (the session's time limit
        leaves it out)."""
        return self._offset_s + (self._last_t - self._held_at if self._held_at is not None else 0.0)

    @property
    def holding(self) -> bool:
        return self._held_at is not None

    def reference(self, t: float) -> RefPoint:
        if self._inside:
            return super().reference(t)
        ref = super().reference(self._local(t))
        if self._held_at is None:
            return ref
        return RefPoint(ref.x_m, ref.y_m, ref.heading_rad, 0.0, 0.0, 0.0)

    def update(self, t: float, pose, sonar_sensor, sonar_m, new_reading: bool) -> None:
        local = self._local(t)
        self._inside = True
        try:
            super().update(local, pose, sonar_sensor, sonar_m, new_reading)
        finally:
            self._inside = False

    def sonar_order(self, t: float, pose):
        local = self._local(t)
        self._inside = True
        try:
            return super().sonar_order(local, pose)
        finally:
            self._inside = False

    @property
    def end_s(self) -> float:
        if self._held_at is not None:
            return math.inf  # a paused run does not end by itself
        return super().end_s + self._offset_s
