"""The rotating sweep while driving: a triangle wave of the heading.

The paper rotates the robot 15 degrees at a time so that the six 11-degree cones, 60 degrees
apart, see into the sectors between them. An omnidirectional robot can turn while it drives: each
sensor pings once every six pings (180 ms), by when a +-30 degree weave of a 2.4 s period has
turned the heading about 9 degrees, so each sensor's look sweeps its 60-degree sector in steps
finer than the paper's, at no cost in time (the turn takes L * 0.87 rad/s = 0.17 m/s of each
wheel's speed).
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
