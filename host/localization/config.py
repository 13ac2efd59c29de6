"""The [localization] table of config/controller.toml: its keys' ranges, checked at load by host/control/config.py."""
from __future__ import annotations

# key -> (low, high, unit); inclusive ranges. Read by host/localization/sonar_ekf.py (docs/localization.md).
RANGES = {
    "localization.travel_sigma_m_per_sqrt_m": (0.0, 1.0, "m/sqrt(m)"),
    "localization.heading_sigma_rad_per_sqrt_m": (0.0, 1.0, "rad/sqrt(m)"),
    "localization.turn_sigma_rad_per_sqrt_rad": (0.0, 1.0, "rad/sqrt(rad)"),
    "localization.creep_sigma_per_sqrt_m": (0.0, 1.0, "1/sqrt(m)"),
    "localization.range_sigma_m": (0.001, 1.0, "m"), "localization.range_sigma_fraction": (0.0, 0.5, ""),
    "localization.gate_sigmas": (1.0, 10.0, ""), "localization.max_incidence_deg": (1.0, 89.0, "deg"),
    "localization.trusted_incidence_deg": (1.0, 89.0, "deg"),
    "localization.initial_sigma_m": (0.001, 10.0, "m"), "localization.initial_sigma_deg": (0.01, 180.0, "deg"),
    "localization.initial_creep_sigma": (0.0, 0.5, ""),
}
BOOLS: frozenset[str] = frozenset()
