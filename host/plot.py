"""Path plots with matplotlib (headless): commanded, odometry and ground-truth paths, the world, a run's account."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402


def draw_world(ax, world, labelled: bool = False) -> None:
    """The world's obstacles (grey) and walls; labelled: one legend entry for each kind."""
    label = "obstacle (true)" if labelled else None
    for c in world.circles:
        ax.add_patch(CirclePatch((c.x_m, c.y_m), c.radius_m, color="0.6", label=label))
        label = None
    for poly in getattr(world, "polygons", ()):
        ax.add_patch(PolygonPatch(poly.points, closed=True, color="0.6", label=label))
        label = None
    label = "wall" if labelled else None
    for x1, y1, x2, y2 in world.segments:
        ax.plot([x1, x2], [y1, y2], color="0.3", lw=1.5, label=label)
        label = None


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
    return _save(fig, path)


ESTIMATE_COLOURS = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def plot_run(path: str | Path, record, planner=None, world=None, robot_radius_m: float | None = None,
             title: str = "") -> Path:
    """One run as it happened: the world, the track, the reference with its detours, the pose
    estimate and the ground truth, the sonar echoes and each obstacle's estimate (in the legend),
    the goal, where the run truly ended and any safe stop; the legend beside the drawing.

    record: a RunRecord (host/control/session.py); planner: the run's planner or None; world:
    the emulator's world, or None on hardware. Writes a PNG; returns its path."""
    from host.eval.metrics import true_positions

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"plot file {path} must end in .png")
    rows = record.rows
    fig, ax = plt.subplots(figsize=(10, 5), dpi=110)
    if world is not None:
        draw_world(ax, world, labelled=True)
    xs, ys = zip(*record.path)
    ax.plot(xs, ys, "k--", lw=1, label="track")
    if planner is not None:
        ax.plot([r["ref_x_m"] for r in rows], [r["ref_y_m"] for r in rows], color="tab:blue", lw=1,
                label="reference (with detours)")
    positions, source = true_positions(rows)
    localized = bool(rows) and "odometry_x_m" in rows[0]
    if localized:
        ax.plot([r["odometry_x_m"] for r in rows], [r["odometry_y_m"] for r in rows], color="tab:orange", lw=0.8,
                label="odometry")
    if source == "ground truth":  # else the estimate is the actual path drawn below
        ax.plot([r["x_m"] for r in rows], [r["y_m"] for r in rows], color="tab:olive" if localized else "tab:orange",
                lw=0.8, label="localized" if localized else "odometry")
    ax.plot(*zip(*positions), color="tab:green", lw=2, label=f"actual path ({source})")
    if planner is not None:
        if planner.hits:
            ax.scatter(*zip(*planner.hits), s=4, color="tab:red", label=f"sonar echoes ({len(planner.hits)})")
        for k, o in enumerate(planner.obstacles, 1):
            ax.add_patch(CirclePatch((o.x_m, o.y_m), o.radius_m, fill=False, ls=":", lw=1.5,
                                     color=ESTIMATE_COLOURS[(k - 1) % len(ESTIMATE_COLOURS)],
                                     label=f"sonar estimate {k}: ({o.x_m:.2f}, {o.y_m:.2f}) m, r {o.radius_m:.2f} m"))
    goal, end = record.path[-1], positions[-1]
    ax.plot(*record.path[0], "ko", ms=5, label="start")
    ax.plot(*goal, marker="*", color="gold", mec="k", ms=14, ls="none", label="goal (the track's end)")
    ax.plot(*end, marker="X", color="tab:green", mec="k", ms=9, ls="none",
            label=f"ended ({source}), {100 * math.dist(end, goal):.1f} cm from the goal")
    if robot_radius_m:
        ax.add_patch(CirclePatch(end, robot_radius_m, fill=False, color="tab:green", ls=":",
                                 label="the robot's disc where it ended"))
    if planner is not None and planner.stopped:
        stop = next(e for e in reversed(planner.events) if e.kind == "stop")
        reason = planner.stopped if len(planner.stopped) <= 60 else planner.stopped[:57] + "..."
        ax.plot(stop.detail["x_m"], stop.detail["y_m"], marker="s", color="tab:red", ms=8, ls="none",
                label=f"safe stop: {reason}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    ax.set_title(title, fontsize=10)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    """Writes the figure and closes it; a file that cannot be written is one ValueError line."""
    try:
        fig.savefig(path, bbox_inches="tight")
    except OSError as exc:
        raise ValueError(f"cannot write plot {path}: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return path
