"""The evaluation's table and plots."""
from __future__ import annotations

import statistics
from pathlib import Path

COLUMNS = [("rms_xtrack_cm", "RMS xtrack cm", "{:.2f}"), ("max_xtrack_cm", "max xtrack cm", "{:.2f}"),
           ("final_error_cm", "final cm", "{:.1f}"), ("time_s", "time s", "{:.2f}"), ("effort", "effort", "{:.2f}"),
           ("saturated", "saturated", "{:.0f}"), ("step_us_median", "step us", "{:.0f}")]


def aggregate(results: list[dict]) -> list[dict]:
    """Mean over seeds of each (scenario, disturbance, controller)."""
    groups: dict[tuple, list[dict]] = {}
    for r in results:
        groups.setdefault((r["scenario"], r["disturbance"], r["controller"]), []).append(r)
    rows = []
    for (scenario, disturbance, controller), rs in groups.items():
        row = dict(scenario=scenario, disturbance=disturbance, controller=controller, seeds=len(rs))
        for key, _, _ in COLUMNS:
            values = [r[key] for r in rs if r.get(key) is not None]
            row[key] = statistics.mean(values) if values else None
        row["rms_xtrack_cm_sd"] = statistics.pstdev([r["rms_xtrack_cm"] for r in rs])
        rows.append(row)
    return rows


def format_table(rows: list[dict]) -> str:
    head = f"{'scenario':<11}{'disturbance':<15}{'controller':<15}" + "".join(f"{label:>15}" for _, label, _ in COLUMNS)
    lines = [head, "-" * len(head)]
    for r in rows:
        cells = "".join(f"{(fmt.format(r[key]) if r[key] is not None else '-'):>15}" for key, _, fmt in COLUMNS)
        lines.append(f"{r['scenario']:<11}{r['disturbance']:<15}{r['controller']:<15}{cells}")
    return "\n".join(lines)


def ratio_lines(rows: list[dict], disturbances, focus: str = "fapc") -> list[str]:
    """FAPC's RMS cross-track error over the best baseline's, per scenario and disturbance."""
    out = []
    keyed = {(r["scenario"], r["disturbance"], r["controller"]): r for r in rows}
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        for d in disturbances:
            mine = keyed.get((scenario, d, focus))
            others = [r for (s, dd, c), r in keyed.items() if s == scenario and dd == d and not c.startswith(focus)]
            if mine and others:
                best = min(others, key=lambda r: r["rms_xtrack_cm"])
                out.append(f"{scenario:<11}{d:<15} {focus} {mine['rms_xtrack_cm']:.2f} cm / best baseline "
                           f"{best['controller']} {best['rms_xtrack_cm']:.2f} cm = {mine['rms_xtrack_cm'] / best['rms_xtrack_cm']:.2f}")
    return out


def plot_paths(out_dir: Path, records: dict, title: str) -> Path:
    """records: (scenario, controller) -> RunRecord for one disturbance; one panel per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenarios = list(dict.fromkeys(s for s, _ in records))
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 4.5), dpi=100, squeeze=False)
    for ax, scenario in zip(axes[0], scenarios):
        first = True
        for (s, controller), rec in records.items():
            if s != scenario:
                continue
            if first:
                xs, ys = zip(*rec.path)
                ax.plot(xs, ys, "k--", lw=1, label="reference")
                first = False
            ax.plot([r["true_x_m"] for r in rec.rows], [r["true_y_m"] for r in rec.rows], lw=1.2, label=controller)
        ax.set_title(scenario)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title)
    path = out_dir / f"eval_paths_{title.replace(' ', '_').replace('%', 'pct')}.png"
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path
