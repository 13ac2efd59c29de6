"""The finished run's PNG plot for the page's download: the track, odometry (the localized pose) and the truth."""
from __future__ import annotations

from pathlib import Path


def plot_outcome(path: Path, outcome, robot) -> Path:
    """As `kiwi run --plot` draws it (host/plot.py), for the outcome of the page's last run."""
    from host.plot import plot_paths

    record, emulator = outcome.record, outcome.emulator
    rows = record.rows
    paths = {"commanded": record.path}
    if record.localizer is not None:
        paths.update(localized=[(r["x_m"], r["y_m"]) for r in rows],
                     odometry=[(r["odometry_x_m"], r["odometry_y_m"]) for r in rows])
    else:
        paths["odometry"] = [(r["x_m"], r["y_m"]) for r in rows]
    if emulator is not None:
        paths["ground truth"] = [(r["true_x_m"], r["true_y_m"]) for r in rows]
    return plot_paths(path, paths, "kiwi ui run", emulator.world if emulator is not None else None, robot.body.radius_m)
