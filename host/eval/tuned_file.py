"""A tuned controller's values as a TOML overlay: its searched keys by table, a header saying how.

Written by hand: the standard library reads TOML but does not write it, and the overlay is flat
tables of numbers with a comment each. Values are written to 6 significant figures; the header's
objective is of the search's own (unrounded) values.
"""
from __future__ import annotations

from host.eval.tuning import RMS_CAP_CM


def _literal(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = f"{float(value):.6g}"
    return text if any(c in text for c in ".en") else text + ".0"  # a float stays a TOML float


def tuned_text(result, training, command: str) -> str:
    """One controller's overlay: a header saying how its values were found, then its searched keys
    (tuned or kept) in their tables; `kiwi eval --tuned` lays it over the base config."""
    changed = {k: v for k, v in result.best.items() if v != result.hand_set[k]}
    lines = [
        f"# {result.controller}: tuned by `{command}`",
        f"# Optuna TPE, {result.trials} evaluations (the first the hand-set values), on the training cases",
        f"# {', '.join(training.scenarios)} x {', '.join(training.disturbances)}, seeds "
        f"{', '.join(map(str, training.seeds))}, world {training.world}.",
        f"# Objective (mean log RMS cross-track cm): hand-set {result.hand_set_objective:.4f}, "
        f"tuned {result.best_objective:.4f}.",
    ]
    if result.failed_runs:
        lines.append(f"# {result.failed_runs} runs of the search failed (counted as {RMS_CAP_CM:g} cm).")
    if not changed:
        lines.append("# The search did no better than the hand-set values: they are kept.")
    tables: dict[str, list[str]] = {}
    for key, value in result.best.items():
        table, _, name = key.partition(".")
        note = f"  # hand-set {_literal(result.hand_set[key])}" if key in changed else "  # hand-set, kept"
        tables.setdefault(table, []).append(f"{name} = {_literal(value)}{note}")
    for table, entries in tables.items():
        lines += ["", f"[{table}]", *entries]
    return "\n".join(lines) + "\n"
