"""A tuned controller's values as a TOML overlay, and setting values in a config file's text.

Both write TOML by hand: the standard library reads it but does not write it. `substitute` sets
values in place so that the comments saying where each hand-set number came from are kept.
"""
from __future__ import annotations

import re

_TABLE = re.compile(r"^\s*\[([A-Za-z0-9_.-]+)\]\s*(#.*)?$")
_ENTRY = re.compile(r"^(\s*)([A-Za-z0-9_-]+)(\s*=\s*)([^#\n]*?)(\s*#.*)?$")


def _literal(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    text = f"{float(value):.6g}"
    return text if any(c in text for c in ".en") else text + ".0"  # a float stays a TOML float


def substitute(text: str, values: dict) -> str:
    """`text` with each "table.key" of `values` set; ValueError if a key is not in the text once."""
    seen: dict[str, int] = {}
    table = ""
    lines = []
    for line in text.splitlines(keepends=True):
        body, newline = (line[:-1], "\n") if line.endswith("\n") else (line, "")
        heading = _TABLE.match(body)
        entry = None if heading else _ENTRY.match(body)
        if heading:
            table = heading.group(1)
        elif entry and f"{table}.{entry.group(2)}" in values:
            key = f"{table}.{entry.group(2)}"
            seen[key] = seen.get(key, 0) + 1
            indent, name, equals, _, comment = entry.groups()
            body = f"{indent}{name}{equals}{_literal(values[key])}{comment or ''}"
        lines.append(body + newline)
    for key in values:
        if seen.get(key, 0) != 1:
            raise ValueError(f"{key} is in the config text {seen.get(key, 0)} times, not once")
    return "".join(lines)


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
    if not changed:
        lines.append("# The search did no better than the hand-set values: they are kept.")
    table = None
    for key, value in result.best.items():
        name_table, _, name = key.partition(".")
        if name_table != table:
            lines += ["", f"[{name_table}]"]
            table = name_table
        note = f"  # hand-set {_literal(result.hand_set[key])}" if key in changed else "  # hand-set, kept"
        lines.append(f"{name} = {_literal(value)}{note}")
    return "\n".join(lines) + "\n"
