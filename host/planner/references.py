"""A reference by name: the built-in line, ellipse and figure eight, or a drawn CSV/JSON file."""
from __future__ import annotations

from host.planner import trajectory as tr
from host.planner.drawn import load_drawn

BUILTIN = ("line", "ellipse", "figure8")


def run_accel_m_s2(robot) -> float:
    """The acceleration `kiwi run`'s references take: half the robot's limit, headroom for feedback."""
    return robot.limits.max_accel_m_s2 / 2


def load_reference(name: str, speed_m_s: float, robot, world=None):
    """The trajectory `name` at `speed_m_s` (TrajectoryError, one line, for a bad file); a drawn
    file must fit the world it will run in, when one is given."""
    accel = run_accel_m_s2(robot)
    if name == "line":
        return tr.line(2.0, speed_m_s, accel)
    if name == "ellipse":
        return tr.ellipse(1.0, 0.6, speed_m_s, accel, center=(-1.0, 0.0))
    if name == "figure8":
        return tr.figure_eight(1.0, speed_m_s, accel)
    return load_drawn(name, robot, speed_m_s, world)


def as_trajectory(reference, speed_m_s: float, robot, world=None):
    """A trajectory as it is, or a name loaded at speed_m_s."""
    return load_reference(reference, speed_m_s, robot, world) if isinstance(reference, str) else reference
