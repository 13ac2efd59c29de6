"""The controller services' contract: a controller config as request data, the inputs' hash, the telemetry fields."""
from __future__ import annotations

import hashlib
import json

# A telemetry batch for /v1/adapt/{session}: "first_seq" and one list per field, a value per sample.
TELEMETRY_FIELDS = ("t", "v", "u", "s", "e", "h")


def config_to_dict(cfg) -> dict:
    """A ControllerConfig back in config/controller.toml's structure (tables of keys)."""
    data: dict = {}
    for key, value in cfg.values.items():
        table, name = key.split(".", 1)
        data.setdefault(table, {})[name] = list(value) if isinstance(value, tuple) else value
    return data


def inputs_hash(robot, cfg) -> str:
    """sha256 of the validated inputs in canonical JSON: the robot computes the same from its own files."""
    canonical = json.dumps({"robot": robot.to_dict(), "controller": config_to_dict(cfg)}, sort_keys=True,
                           separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode()).hexdigest()
