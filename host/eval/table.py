"""The evaluation's table, its intervals over seeds, FAPC's ratio to the best baseline, and plots."""
from __future__ import annotations

import statistics
from pathlib import Path

COLUMNS = [("rms_xtrack_cm", "RMS xtrack cm", "{:.2f}"), ("max_xtrack_cm", "max xtrack cm", "{:.2f}"),
           ("final_error_cm", "final cm", "{:.1f}"), ("time_s", "time s", "{:.2f}"), ("effort", "effort", "{:.2f}"),
           ("saturated", "saturated", "{:.0f}"), ("step_us_median", "step us", "{:.0f}")]


def aggregate(results: list[dict]) -> list[dict]:
    """Mean over seeds of each (scenario, disturbance, controller), the RMS error's 95 % interval, and
    each seed's RMS (for the paired ratios)."""
    from host.eval.intervals import mean_interval

    groups: dict[tuple, list[dict]] = {}
    for r in results:
        groups.setdefault((r["scenario"], r["disturbance"], r["controller"]), []).append(r)
    rows = []
    for (scenario, disturbance, controller), rs in groups.items():
        row = dict(scenario=scenario, disturbance=disturbance, controller=controller, seeds=len(rs),
                   config=rs[0].get("config", "-"))
        for key, _, _ in COLUMNS:
            values = [r[key] for r in rs if r.get(key) is not None]
            row[key] = statistics.mean(values) if values else None
        rms = [r["rms_xtrack_cm"] for r in rs]
        _, row["rms_xtrack_cm_low"], row["rms_xtrack_cm_high"] = mean_interval(rms)
        row["rms_xtrack_cm_sd"] = statistics.pstdev(rms)
        row["rms_by_seed"] = {r["seed"]: r["rms_xtrack_cm"] for r in rs}
        rows.append(row)
    return rows


def _interval(low, high) -> str:
    return "-" if low is None else f"{low:.2f}-{high:.2f}"


def format_table(rows: list[dict]) -> str:
    head = (f"{'scenario':<11}{'disturbance':<15}{'controller':<15}" + "".join(f"{label:>15}" for _, label, _ in COLUMNS[:1])
            + f"{'95% interval':>15}" + "".join(f"{label:>15}" for _, label, _ in COLUMNS[1:]) + "  config")
    lines = [head, "-" * len(head)]
    for r in rows:
        cells = [f"{(fmt.format(r[key]) if r[key] is not None else '-'):>15}" for key, _, fmt in COLUMNS]
        cells.insert(1, f"{_interval(r['rms_xtrack_cm_low'], r['rms_xtrack_cm_high']):>15}")
        lines.append(f"{r['scenario']:<11}{r['disturbance']:<15}{r['controller']:<15}{''.join(cells)}  {r['config']}")
    return "\n".join(lines)


def ratios(rows: list[dict], disturbances, focus: str = "fapc") -> list[dict]:
    """FAPC's mean RMS cross-track error over the best baseline's (the least mean over the seeds all
    ran; `open` and FAPC's own variants are not baselines), per scenario and disturbance, with a
    paired 95 % interval in which each resample picks its own best."""
    from host.eval.intervals import ratio_interval

    out = []
    keyed = {(r["scenario"], r["disturbance"], r["controller"]): r for r in rows}
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        for d in disturbances:
            mine = keyed.get((scenario, d, focus))
            others = [r for (s, dd, c), r in keyed.items() if s == scenario and dd == d
                      and not c.startswith(focus) and c != "open"]
            if not (mine and others):
                continue
            seeds = sorted(set(mine["rms_by_seed"]).intersection(*(o["rms_by_seed"] for o in others)))
            if not seeds:
                continue
            runs = {r["controller"]: [r["rms_by_seed"][s] for s in seeds] for r in (mine, *others)}
            best = min((o["controller"] for o in others), key=lambda c: statistics.fmean(runs[c]))
            ratio, low, high = ratio_interval(runs[focus], *(runs[o["controller"]] for o in others))
            out.append(dict(scenario=scenario, disturbance=d, controller=focus,
                            rms_xtrack_cm=statistics.fmean(runs[focus]), best_baseline=best,
                            best_rms_xtrack_cm=statistics.fmean(runs[best]),
                            ratio=ratio, ratio_low=low, ratio_high=high, seeds=len(seeds)))
    return out


def ratio_lines(ratio_rows: list[dict]) -> list[str]:
    return [f"{r['scenario']:<11}{r['disturbance']:<15} {r['controller']} {r['rms_xtrack_cm']:.2f} cm / best baseline "
            f"{r['best_baseline']} {r['best_rms_xtrack_cm']:.2f} cm = {r['ratio']:.2f}"
            + (f" (95% interval {r['ratio_low']:.2f}-{r['ratio_high']:.2f})" if r["ratio_low"] is not None else "")
            for r in ratio_rows]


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
