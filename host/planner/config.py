"""The [avoidance] table of config/controller.toml: its keys' ranges and switches, checked at load by host/control/config.py."""
from __future__ import annotations

# key -> (low, high, unit); inclusive ranges. Read by host/planner/avoidance.py (docs/avoidance.md).
RANGES = {
    "avoidance.safety_distance_m": (0.1, 3.0, "m"), "avoidance.stop_distance_m": (0.02, 1.0, "m"),
    "avoidance.assumed_radius_m": (0.01, 2.0, "m"), "avoidance.margin_m": (0.0, 1.0, "m"),
    "avoidance.rejoin_m": (0.0, 3.0, "m"), "avoidance.max_offset_m": (0.2, 5.0, "m"),
    "avoidance.sweep_amplitude_deg": (0.0, 60.0, "deg"), "avoidance.sweep_period_s": (0.2, 20.0, "s"),
    "avoidance.stationary_sweep_step_deg": (1.0, 60.0, "deg"), "avoidance.stationary_sweep_steps": (1, 12, ""),
}
BOOLS = frozenset({"avoidance.sweep_at_start", "avoidance.sweep_after_stop", "avoidance.focus_sonars"})
