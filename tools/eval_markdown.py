"""The comparison table of docs/control.md from `kiwi eval`'s eval.json files, in Markdown.

One row a path and disturbance: each controller's mean RMS cross-track error (cm) with its 95 %
interval over the seeds, then FAPC's ratio to the best baseline with its paired interval, both
computed again from the file's runs with this checkout's statistics (host/eval/table.py).
With --against OLD.json: each controller's geometric mean, over the cases both files ran, of its
RMS error here over there (below 1: better here), with the range of the per-case ratios.
Usage: python tools/eval_markdown.py out/eval-lab/eval.json [out/eval-empty/eval.json ...]
       python tools/eval_markdown.py out/eval-tuned-lab/eval.json --against out/eval-handset-lab/eval.json
"""
import argparse
import json
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from host.eval.table import aggregate, ratios as ratio_rows  # noqa: E402


def _cell(row) -> str:
    if row is None:
        return "-"
    if row.get("rms_xtrack_cm_low") is None:
        return f"{row['rms_xtrack_cm']:.2f}"
    return f"{row['rms_xtrack_cm']:.2f} ({row['rms_xtrack_cm_low']:.2f}-{row['rms_xtrack_cm_high']:.2f})"


def recomputed(document: dict) -> dict:
    """The table and the ratios again from the runs, with this checkout's statistics."""
    if not document.get("results"):
        return document
    rows = aggregate(document["results"])
    disturbances = list(dict.fromkeys(r["disturbance"] for r in rows))
    return {**document, "table": rows, "ratios": ratio_rows(rows, disturbances)}


def markdown(document: dict) -> str:
    document = recomputed(document)
    rows = document["table"]
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    keyed = {(r["scenario"], r["disturbance"], r["controller"]): r for r in rows}
    ratios = {(r["scenario"], r["disturbance"]): r for r in document.get("ratios", [])}
    seeds = document.get("seeds", [])
    world = document.get("world", "?")
    where = f"{world}, localized against its walls" if document.get("localized") else f"{world}, odometry alone"
    lines = [f"{where}; seeds {seeds[0]}-{seeds[-1]} ({len(seeds)}); configs: "
             + ", ".join(f"{c} `{p}`" for c, p in document.get("configs", {}).items()), "",
             "| path, disturbance | " + " | ".join(controllers) + " | fapc / best baseline |",
             "|-" * (len(controllers) + 2) + "|"]
    for scenario, disturbance in dict.fromkeys((r["scenario"], r["disturbance"]) for r in rows):
        cells = [_cell(keyed.get((scenario, disturbance, c))) for c in controllers]
        ratio = ratios.get((scenario, disturbance))
        if ratio is None:
            text = "-"
        elif ratio["ratio_low"] is None:  # one seed: no interval
            text = f"{ratio['ratio']:.2f} {ratio['best_baseline']}"
        else:
            text = f"{ratio['ratio']:.2f} ({ratio['ratio_low']:.2f}-{ratio['ratio_high']:.2f}) {ratio['best_baseline']}"
        lines.append(f"| {scenario}, {disturbance} | " + " | ".join(cells) + f" | {text} |")
    return "\n".join(lines)


def against(document: dict, old: dict) -> str:
    """Per controller: the geometric-mean ratio of its RMS errors, this document's over the old one's."""
    before = {(r["scenario"], r["disturbance"], r["controller"]): r for r in recomputed(old)["table"]}
    ratios: dict[str, list[float]] = {}
    for r in recomputed(document)["table"]:
        other = before.get((r["scenario"], r["disturbance"], r["controller"]))
        if other is not None:
            ratios.setdefault(r["controller"], []).append(r["rms_xtrack_cm"] / other["rms_xtrack_cm"])
    lines = ["| controller | cases | geometric-mean ratio | range |", "|-|-|-|-|"]
    for controller, values in ratios.items():
        mean = math.exp(sum(map(math.log, values)) / len(values))
        lines.append(f"| {controller} | {len(values)} | {mean:.3f} | {min(values):.2f}-{max(values):.2f} |")
    return "\n".join(lines)


def _load(name: str) -> dict:
    try:
        with open(name, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as exc:
        sys.exit(f"{name}: cannot read an eval.json: {exc}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+")
    parser.add_argument("--against", metavar="OLD", help="compare each controller with another eval.json")
    args = parser.parse_args()
    for i, name in enumerate(args.files):
        document = _load(name)
        print(("\n" if i else "") + (against(document, _load(args.against)) if args.against else markdown(document)))


if __name__ == "__main__":
    main()
