"""The study's results: a table by kind and size (mean over maps and seeds), CSV rows and plots."""
from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

# (column, header, format) of the printed table.
COLUMNS = (
    ("precompute_s", "precompute ms", lambda v: f"{v * 1e3:8.1f}"),
    ("bytes", "bytes", lambda v: f"{v:8.0f}"),
    ("gzip_bytes", "gzip B", lambda v: f"{v:7.0f}"),
    ("query_ms_median", "query ms", lambda v: f"{v:7.2f}"),
    ("query_ms_p95", "q p95 ms", lambda v: f"{v:7.2f}"),
    ("ratio_mean", "len/opt", lambda v: f"{v:7.3f}"),
    ("raw_ratio_mean", "raw/opt", lambda v: f"{v:7.3f}"),
    ("success", "solved", lambda v: f"{v:6.0%}"),
    ("changed_success", "repaired", lambda v: f"{v:8.0%}"),
    ("changed_ratio_mean", "rep/opt", lambda v: f"{v:7.3f}"),
)


def aggregate(rows: list[dict]) -> dict[tuple[str, int], dict[str, float]]:
    groups: dict[tuple[str, int], list[dict]] = defaultdict(list)
    for row in rows:
        groups[(row["kind"], row["nodes"])].append(row)
    out = {}
    for key, members in sorted(groups.items()):
        out[key] = {}
        for column, _, _ in COLUMNS:
            values = [m[column] for m in members if not math.isnan(m[column])]
            out[key][column] = float(np.mean(values)) if values else math.nan
    return out


def table(rows: list[dict]) -> str:
    header = f"{'kind':<9} {'nodes':>5} " + " ".join(f"{h:>{max(len(h), 7)}}" for _, h, _ in COLUMNS)
    lines = [header, "-" * len(header)]
    for (kind, nodes), values in aggregate(rows).items():
        cells = []
        for column, h, fmt in COLUMNS:
            v = values[column]
            cells.append(f"{'-' if math.isnan(v) else fmt(v).strip():>{max(len(h), 7)}}")
        lines.append(f"{kind:<9} {nodes:>5} " + " ".join(cells))
    return "\n".join(lines)


def write_csv(rows: list[dict], path: Path) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(sorted(rows, key=lambda r: (r["map"], r["kind"], r["nodes"], r["seed"])))


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (("precompute_s", "precompute (ms)", 1e3), ("bytes", "bytes sent to the robot", 1.0),
              ("query_ms_median", "robot query, median (ms)", 1.0), ("ratio_mean", "path length / optimum", 1.0),
              ("changed_success", "solved after unknown obstacles", 100.0))
    agg = aggregate(rows)
    kinds = sorted({k for k, _ in agg})
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6))
    for ax, (column, title, scale) in zip(axes, panels):
        for kind in kinds:
            sizes = sorted(n for k, n in agg if k == kind)
            ax.plot(sizes, [agg[(kind, n)][column] * scale for n in sizes], marker="o", label=kind)
        ax.set_xscale("log")
        ax.set_xlabel("roadmap nodes")
        ax.set_title(title + (" (%)" if scale == 100.0 else ""), fontsize=10)
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
