"""A stroke from the page made a trajectory by host/planner/drawn.py, the very code a drawn file goes through."""
from __future__ import annotations

import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from host.planner.drawn import load_drawn
from host.planner.trajectory import TrajectoryError


@dataclass
class CheckedStroke:
    trajectory: object  # host/planner/trajectory.py's Trajectory, relative to the robot's start
    points_world: list  # its resampled path placed at the robot's start pose, in the world's metres

    def summary(self) -> dict:
        t = self.trajectory
        return dict(length_m=round(t.length_m, 3), duration_s=round(t.duration_s, 2), n_points=len(self.points_world))


def _checked(path: Path, label: str, robot, speed_m_s: float, origin) -> CheckedStroke:
    try:
        trajectory = load_drawn(path, robot, speed_m_s)
    except TrajectoryError as exc:
        # drawn.py names the file; the page's stroke has no file name worth showing.
        raise TrajectoryError(str(exc).replace(str(path), label)) from None
    ox, oy, oh = origin
    c, s = math.cos(oh), math.sin(oh)
    points = [(ox + c * x - s * y, oy + s * x + c * y) for x, y in trajectory.points]
    return CheckedStroke(trajectory, points)


def check_stroke(points_px, scale_m_per_px: float, robot, speed_m_s: float, origin) -> CheckedStroke:
    """Pixel points (y down) as drawn: resampled, smoothed, limit-checked; TrajectoryError says why not."""
    with tempfile.TemporaryDirectory(prefix="kiwi-ui-") as folder:
        path = Path(folder) / "stroke.json"
        path.write_text(json.dumps({"points": [list(p) for p in points_px], "units": "px",
                                    "scale_m_per_px": scale_m_per_px}))
        return _checked(path, "stroke", robot, speed_m_s, origin)


def check_file(name: str, text: str, robot, speed_m_s: float, origin) -> CheckedStroke:
    """A loaded stroke file (CSV or JSON, as `kiwi run --trajectory FILE` takes it)."""
    with tempfile.TemporaryDirectory(prefix="kiwi-ui-") as folder:
        path = Path(folder) / Path(name).name
        path.write_text(text)
        return _checked(path, name, robot, speed_m_s, origin)
