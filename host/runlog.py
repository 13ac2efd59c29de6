"""Run logs: one JSON object per line (`.jsonl`) or CSV (`.csv`), chosen by the file's suffix."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path


class RunLog:
    """Rows of flat dicts. CSV takes its columns from the first row."""

    def __init__(self, path: str | Path | None):
        self.path = Path(path) if path else None
        self._file = None
        self._csv = None
        if self.path is not None:
            if self.path.suffix not in (".jsonl", ".csv"):
                raise ValueError(f"log file {self.path} must end in .jsonl or .csv")
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._file = self.path.open("w", newline="")
            except OSError as exc:
                raise ValueError(f"cannot write log file {self.path}: {exc.strerror}") from None

    def write(self, row: dict) -> None:
        if self._file is None:
            return
        clean = {k: (round(v, 6) if isinstance(v, float) and math.isfinite(v) else v) for k, v in row.items()}
        if self.path.suffix == ".jsonl":
            self._file.write(json.dumps(clean) + "\n")
        else:
            if self._csv is None:
                self._csv = csv.DictWriter(self._file, fieldnames=list(clean), extrasaction="ignore")
                self._csv.writeheader()
            self._csv.writerow(clean)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
