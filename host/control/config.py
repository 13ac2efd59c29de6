"""config/controller.toml, validated at load: ranges, a stable reference model, sane gains."""
from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

from host.localization import config as localization_config
from host.planner import config as planner_config

DEFAULT_PATH = pathlib.Path(__file__).resolve().parents[2] / "config" / "controller.toml"


class ControllerConfigError(ValueError):
    """One line naming the file, the key and what is wrong."""


# key -> (low, high, unit); inclusive ranges. The controller's own tables; [localization] is
# host/localization/config.py's, [avoidance] host/planner/config.py's.
_RANGES = {
    "outer.kp_xy": (0.0, 20.0, "1/s"), "outer.ki_xy": (0.0, 20.0, "1/s^2"),
    "outer.kp_heading": (0.0, 20.0, "1/s"), "outer.ki_heading": (0.0, 20.0, "1/s^2"),
    "outer.integral_limit_m": (0.0, 2.0, "m"), "outer.integral_limit_rad": (0.0, 3.2, "rad"),
    "outer.wheel_accel_limit_m_s2": (0.1, 50.0, "m/s^2"),
    "outer.lag_allowance_m": (0.0, 1.0, "m"), "outer.lag_span_m": (0.01, 2.0, "m"),
    # The headroom stays within the 0.95 of the top speed that FAPC's outer loop allows a wheel
    # (fapc.V_LIMIT_FRACTION): a clock allowing more would plan what the loop then scales down.
    "outer.min_time_rate": (0.05, 1.0, ""), "outer.speed_headroom_fraction": (0.3, 0.95, ""),
    "outer.feasibility_lookahead_s": (0.0, 2.0, "s"), "outer.time_rate_recovery_per_s": (0.1, 100.0, "1/s"),
    "reference.time_constant_s": (0.005, 5.0, "s"),
    "lyapunov.q": (1e-6, 1e6, ""),
    "adaptation.gamma_a": (0.0, 1e4, ""), "adaptation.gamma_b": (0.0, 1e4, ""),
    "adaptation.gamma_d": (0.0, 1e4, ""),
    "adaptation.b_min_fraction": (0.01, 1.0, ""), "adaptation.b_max_fraction": (1.0, 100.0, ""),
    "adaptation.a_max_fraction": (1.0, 100.0, ""), "adaptation.dead_zone_max_steps": (0.0, 120.0, "steps"),
    "adaptation.min_excitation_fraction": (0.0, 0.5, ""),
    "adaptation.leakage": (0.0, 100.0, "1/s"), "adaptation.error_dead_band_m_s": (0.0, 1.0, "m/s"),
    "adaptation.residual_weight_s": (0.0, 2.0, "s"),
    "feedback.ke": (0.0, 200.0, "1/s"), "feedback.ki": (0.0, 2000.0, "1/s^2"),
    "prediction.initial_delay_s": (0.0, 2.0, "s"), "prediction.max_delay_s": (0.0, 5.0, "s"),
    "pid.kp": (0.0, 100.0, ""), "pid.ki": (0.0, 1000.0, "1/s"), "pid.kd": (0.0, 10.0, "s"),
    "pid.integral_limit": (0.0, 1.0, ""),
    "pdc.decay_rate": (0.0, 100.0, "1/s"),
    # The disturbance state's intensity above 0: at 0 the bias stays at 0 and the MPC is no
    # longer offset-free.
    "mpc.horizon_steps": (2, 100, "steps"), "mpc.move_weight": (0.0, 100.0, "(m/s)^2"),
    "mpc.disturbance_noise_m_s3": (0.01, 100.0, "m/s^3"), "mpc.max_iterations": (10, 10000, ""),
    "mpc.tolerance": (1e-7, 1e-2, ""),
    "mrac.gamma": (0.0, 1e4, ""), "mrac.time_constant_s": (0.005, 5.0, "s"), "mrac.sigma": (0.0, 100.0, "1/s"),
    "mrac.b_min_fraction": (0.01, 1.0, ""), "mrac.b_max_fraction": (1.0, 100.0, ""),
    "mrac.a_min_fraction": (0.0, 1.0, ""), "mrac.a_max_fraction": (1.0, 100.0, ""),
    "estimation.learn_noise_s": (0.0, 60.0, "s"), "estimation.start_offset_window_s": (0.0, 5.0, "s"),
    "estimation.bias_noise_m_s3": (0.0, 100.0, "m/s^3"),
}
_LISTS = {"fuzzy.centers"}
_INTEGERS = {"mpc.horizon_steps", "mpc.max_iterations"}
_BOOLS = {"prediction.enabled", "outer.time_scaling", "outer.feasible_time_scaling", "mpc.preview"}

# The other tables' ranges and switches live beside the code they configure; checked here, at load.
_PACKAGE_TABLES = {"localization": localization_config, "avoidance": planner_config}


def _gathered():
    """(ranges, bools) of every table: the controller's above, then each package's, in that order."""
    ranges, bools = dict(_RANGES), set(_BOOLS)
    for table, module in _PACKAGE_TABLES.items():
        for key in (*module.RANGES, *module.BOOLS):
            if not key.startswith(f"{table}.") or key in ranges or key in bools or key in _LISTS:
                raise RuntimeError(f"{module.__name__}: key {key} is not its own [{table}] key")
        ranges.update(module.RANGES)
        bools.update(module.BOOLS)
    return ranges, frozenset(bools)


_ALL_RANGES, _ALL_BOOLS = _gathered()


@dataclass(frozen=True)
class ControllerConfig:
    values: dict  # "table.key" -> value
    source: str

    def __getitem__(self, key: str):
        return self.values[key]

    @property
    def fuzzy_centers(self) -> tuple[float, ...]:
        return tuple(self.values["fuzzy.centers"])


def flatten(data: dict, source: str) -> dict:
    """{table: {key: value}} -> {"table.key": value}; ControllerConfigError if a top-level entry is not a table."""
    flat = {}
    for table, body in data.items():
        if not isinstance(body, dict):
            raise ControllerConfigError(f"{source}: {table} must be a table")
        for key, value in body.items():
            flat[f"{table}.{key}"] = value
    return flat


def config_from_dict(data: dict, source: str = "<dict>") -> ControllerConfig:
    flat = flatten(data, source)
    known = set(_ALL_RANGES) | _LISTS | _ALL_BOOLS
    for key in flat:
        if key not in known:
            raise ControllerConfigError(f"{source}: unknown key {key}")
    for key in sorted(known):
        if key not in flat:
            raise ControllerConfigError(f"{source}: {key} is missing")
    for key, (low, high, unit) in _ALL_RANGES.items():
        value = flat[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ControllerConfigError(f"{source}: {key} = {value!r} must be a finite number")
        if not low <= value <= high:
            raise ControllerConfigError(f"{source}: {key} = {value:g} is out of range {low:g}-{high:g} {unit}".rstrip())
        if key in _INTEGERS and value != int(value):
            raise ControllerConfigError(f"{source}: {key} = {value:g} must be a whole number")
        flat[key] = float(value)
    for key in _ALL_BOOLS:
        if not isinstance(flat[key], bool):
            raise ControllerConfigError(f"{source}: {key} = {flat[key]!r} must be true or false")
    centers = flat["fuzzy.centers"]
    if (not isinstance(centers, list) or len(centers) < 2
            or any(isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c) for c in centers)
            or any(b <= a for a, b in zip(centers, centers[1:])) or abs(centers[0]) > 1.5 or abs(centers[-1]) > 1.5):
        raise ControllerConfigError(f"{source}: fuzzy.centers = {centers!r} must be >= 2 increasing numbers within +-1.5")
    if flat["adaptation.b_min_fraction"] >= flat["adaptation.b_max_fraction"]:
        raise ControllerConfigError(f"{source}: adaptation.b_min_fraction must be below adaptation.b_max_fraction")
    if flat["prediction.initial_delay_s"] > flat["prediction.max_delay_s"]:
        raise ControllerConfigError(f"{source}: prediction.initial_delay_s exceeds prediction.max_delay_s")
    return ControllerConfig(flat, source)


def read_tables(path=None) -> dict:
    """The file's tables as read, not yet checked (default config/controller.toml)."""
    from host.textfile import load_toml

    path = pathlib.Path(path) if path else DEFAULT_PATH
    return load_toml(path, str(path), ControllerConfigError)


def load_controller_config(path=None) -> ControllerConfig:
    return config_from_dict(read_tables(path), str(path or DEFAULT_PATH))
