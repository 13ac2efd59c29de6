"""The avoidance planner a run's session builds on its placed track: RunSpec's avoid, speed, acceleration, class."""
from __future__ import annotations

from host.run.spec import RunSpec


def avoidance_factory(spec: RunSpec):
    """The planner the session builds on the placed track, or None without avoidance (spec.avoids)."""
    if not spec.avoids:
        return None
    from host.planner.avoidance import AvoidancePlanner
    from host.planner.references import run_accel_m_s2

    cls = spec.planner_class or AvoidancePlanner
    speed = spec.planner_speed_m_s if spec.planner_speed_m_s is not None else spec.speed_m_s
    accel = spec.planner_accel_m_s2 if spec.planner_accel_m_s2 is not None else run_accel_m_s2(spec.robot)
    # A known room's walls bound the detours and explain their own echoes (the obstacles are to be found).
    walls = None
    if spec.room is not None:
        from host.localization.wall_map import WallMap

        walls = WallMap.from_world(spec.room, walls_only=True).segments or None
    return lambda path: cls(spec.robot, spec.cfg, path, speed, accel, walls)
