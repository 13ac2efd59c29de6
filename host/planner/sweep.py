"""The rotating sweep: a triangle wave of the heading while driving, and 15-degree steps at rest.

The paper rotates the robot 15 degrees at a time so that the six 11-degree cones, 60 degrees
apart, see into the sectors between them. An omnidirectional robot can turn while it drives:
the sensor along the motion pings every 60 ms (sonar_focus.py), by when a +-20 degree weave of
a 2.4 s period has turned the heading 2 degrees, so its look sweeps its sector in steps finer
than the paper's without stopping (the turn takes L * 0.58 rad/s = 0.12 m/s of each wheel's
speed; docs/avoidance.md measures the blind gaps a 20-degree swing leaves).
"""
from __future__ import annotations


def weave(t_s: float, amplitude_rad: float, period_s: float) -> tuple[float, float]:
    """(heading offset, its rate) at t: 0 at t = 0, +amplitude at a quarter period, -amplitude at
    three quarters."""
    if amplitude_rad <= 0.0:
        return 0.0, 0.0
    rate = 4.0 * amplitude_rad / period_s
    phase = (t_s % period_s) / period_s
    if phase < 0.25:
        return rate * phase * period_s, rate
    if phase < 0.75:
        return amplitude_rad - rate * (phase - 0.25) * period_s, -rate
    return -amplitude_rad + rate * (phase - 0.75) * period_s, rate


class StationarySweep:
    """A reference that stands at xy and turns the heading out in steps and back, dwelling at
    each step until every sensor has pinged: the paper's 15-degree steps, for a robot at rest.

    Three steps of 15 degrees put each 11-degree cone at 0, 15, 30 and 45 degrees past its own
    direction, so the six cones together see all round but for 4-degree slivers.
    """

    name = "sweep"

    def __init__(self, xy, heading_rad: float, step_rad: float, steps: int, dwell_s: float, yaw_rate_rad_s: float,
                 settle_s: float = 0.0):
        """settle_s: stand still this long first (a robot that has just stopped may still be moving)."""
        self.xy, self.heading = (float(xy[0]), float(xy[1])), heading_rad
        self.rate = yaw_rate_rad_s
        offsets = [step_rad * k for k in range(1, steps + 1)] + [0.0]
        # (start time, start offset, end offset, turn time, dwell time) of each move.
        self.moves, t, last = [], settle_s, 0.0
        for offset in offsets:
            turn = abs(offset - last) / yaw_rate_rad_s
            self.moves.append((t, last, offset, turn, dwell_s if offset else 0.0))
            t += turn + (dwell_s if offset else 0.0)
            last = offset
        self.duration_s = t

    def offset(self, t_s: float) -> tuple[float, float]:
        """(heading offset, its rate) at t."""
        for start, a, b, turn, dwell in self.moves:
            if t_s < start:
                return a, 0.0  # settling before the first turn
            if t_s < start + turn:
                u = max(0.0, t_s - start) / turn if turn > 0 else 1.0
                return a + (b - a) * u, (self.rate if b > a else -self.rate)
            if t_s < start + turn + dwell:
                return b, 0.0
        return 0.0, 0.0

    def __call__(self, t_s: float):
        from host.control.base import RefPoint

        offset, rate = self.offset(t_s)
        return RefPoint(self.xy[0], self.xy[1], self.heading + offset, 0.0, 0.0, rate)
