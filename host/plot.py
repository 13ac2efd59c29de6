"""Path plots with matplotlib (headless): commanded, odometry and ground-truth paths, and the world."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402


def draw_world(ax, world) -> None:
    for c in world.circles:
        ax.add_patch(CirclePatch((c.x_m, c.y_m), c.radius_m, color="0.6"))
    for poly in getattr(world, "polygons", ()):
        ax.add_patch(PolygonPatch(poly.points, closed=True, color="0.6"))
    for x1, y1, x2, y2 in world.segments:
        ax.plot([x1, x2], [y1, y2], color="0.3", lw=1.5)


def plot_paths(path: str | Path, paths: dict[str, list[tuple[float, float]]], title: str, world=None,
               robot_radius_m: float | None = None) -> Path:
    """paths: label -> [(x, y), ...]. Writes a PNG; returns its path."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"plot file {path} must end in .png")
    fig, ax = plt.subplots(figsize=(7, 6), dpi=110)
    if world is not None:
        draw_world(ax, world)
    styles = {"commanded": dict(ls="--", color="tab:blue"), "odometry": dict(color="tab:orange"),
              "ground truth": dict(color="tab:green", lw=2)}
    for label, points in paths.items():
        if points:
            xs, ys = zip(*points)
            ax.plot(xs, ys, label=label, **styles.get(label, {}))
    if robot_radius_m and paths.get("ground truth"):
        x, y = paths["ground truth"][-1]
        ax.add_patch(CirclePatch((x, y), robot_radius_m, fill=False, color="tab:green", ls=":"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    try:
        fig.savefig(path, bbox_inches="tight")
    except OSError as exc:
        raise ValueError(f"cannot write plot {path}: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return path
