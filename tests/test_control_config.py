"""Controller configuration is refused at load when it is bad, with one clear line."""
import tomllib

import numpy as np
import pytest

from host.control.config import DEFAULT_PATH, ControllerConfigError, config_from_dict, load_controller_config
from host.control.fuzzy import memberships
from host.control.lyapunov import UnstableReferenceModel, lyapunov_p

BASE = tomllib.loads(DEFAULT_PATH.read_text())


def variant(table, key, value):
    data = {t: dict(v) for t, v in BASE.items()}
    if value is None:
        del data[table][key]
    else:
        data[table][key] = value
    return data


def test_the_shipped_config_loads():
    cfg = load_controller_config()
    assert cfg["reference.time_constant_s"] > 0 and len(cfg.fuzzy_centers) == 3


@pytest.mark.parametrize("table, key, value, expect", [
    ("reference", "time_constant_s", -0.1, "reference.time_constant_s = -0.1 is out of range"),
    ("reference", "time_constant_s", 0.0, "reference.time_constant_s = 0 is out of range"),
    ("outer", "kp_xy", 1e9, "outer.kp_xy = 1e+09 is out of range"),
    ("outer", "kp_xy", "fast", "outer.kp_xy = 'fast' must be a finite number"),
    ("adaptation", "gamma_b", float("nan"), "adaptation.gamma_b = nan must be a finite number"),
    ("adaptation", "b_min_fraction", 0.9, None),
    ("fuzzy", "centers", [0.5, 0.1], "fuzzy.centers"),
    ("lyapunov", "q", -1.0, "lyapunov.q = -1 is out of range"),
    ("pid", "kp", None, "pid.kp is missing"),
    ("prediction", "enabled", "yes", "prediction.enabled = 'yes' must be true or false"),
    ("adaptation", "residual_weight_s", -0.1, "adaptation.residual_weight_s = -0.1 is out of range"),
    ("estimation", "bias_noise_m_s3", None, "estimation.bias_noise_m_s3 is missing"),
    # [avoidance] and [localization]: their ranges live in host/planner/config.py and
    # host/localization/config.py, and are still checked when the file is loaded.
    ("avoidance", "safety_distance_m", 5.0, "avoidance.safety_distance_m = 5 is out of range 0.1-3 m"),
    ("avoidance", "stationary_sweep_steps", 0, "avoidance.stationary_sweep_steps = 0 is out of range 1-12"),
    ("avoidance", "focus_sonars", 1, "avoidance.focus_sonars = 1 must be true or false"),
    ("avoidance", "margin_m", None, "avoidance.margin_m is missing"),
    ("localization", "gate_sigmas", 0.5, "localization.gate_sigmas = 0.5 is out of range 1-10"),
    ("localization", "range_sigma_m", "far", "localization.range_sigma_m = 'far' must be a finite number"),
    ("localization", "max_incidence_deg", 90.0, "localization.max_incidence_deg = 90 is out of range 1-89 deg"),
])
def test_bad_values_are_refused_with_one_line(table, key, value, expect):
    data = variant(table, key, value)
    if expect is None:
        config_from_dict(data)
        return
    with pytest.raises(ControllerConfigError) as info:
        config_from_dict(data, "controller.toml")
    assert expect in str(info.value) and "\n" not in str(info.value)


def test_unknown_key_and_inverted_bounds_are_refused():
    data = variant("outer", "kp_typo", 1.0)
    with pytest.raises(ControllerConfigError, match="unknown key outer.kp_typo"):
        config_from_dict(data)
    data = variant("adaptation", "b_min_fraction", 1.0)
    data["adaptation"]["b_max_fraction"] = 1.0
    with pytest.raises(ControllerConfigError, match="b_min_fraction must be below"):
        config_from_dict(data)


def test_an_unstable_reference_model_is_refused_by_the_lyapunov_solver():
    with pytest.raises(UnstableReferenceModel, match="negative real parts"):
        lyapunov_p([[0.5]], [[1.0]])
    p = lyapunov_p([[-1 / 0.06]], [[1.0]])
    assert p[0, 0] == pytest.approx(0.03)  # P = Q tau / 2 for a first-order model
    a = np.array([[0.0, 1.0], [-4.0, -2.0]])
    p2 = lyapunov_p(a, np.eye(2))
    assert np.allclose(a.T @ p2 + p2 @ a, -np.eye(2)) and np.all(np.linalg.eigvalsh(p2) > 0)


def test_memberships_are_a_partition_of_unity():
    for theta in np.linspace(-1.5, 1.5, 61):
        h = memberships(float(theta), (-0.6, 0.0, 0.6))
        assert abs(sum(h) - 1.0) < 1e-12 and min(h) >= 0.0


def test_each_package_owns_its_tables_ranges():
    """[avoidance] beside the planner, [localization] beside the localizer; the controller's own
    list holds neither, and the three together are exactly the keys of the shipped file."""
    from host.control import config as control_config
    from host.localization import config as localization_config
    from host.planner import config as planner_config

    assert not any(k.startswith(("avoidance.", "localization.")) for k in (*control_config._RANGES, *control_config._BOOLS))
    assert all(k.startswith("avoidance.") for k in (*planner_config.RANGES, *planner_config.BOOLS))
    assert all(k.startswith("localization.") for k in (*localization_config.RANGES, *localization_config.BOOLS))
    shipped = {f"{table}.{key}" for table, body in BASE.items() for key in body}
    owned = (set(control_config._RANGES) | control_config._BOOLS | control_config._LISTS | set(planner_config.RANGES)
             | planner_config.BOOLS | set(localization_config.RANGES) | localization_config.BOOLS)
    assert owned == shipped
    assert {k for k in shipped if k.startswith("avoidance.")} == set(planner_config.RANGES) | planner_config.BOOLS
    assert {k for k in shipped if k.startswith("localization.")} == set(localization_config.RANGES)


@pytest.mark.parametrize("module", ["host.control.config", "host.planner.config", "host.localization.config",
                                    "host.planner.avoidance", "host.localization.sonar_ekf"])
def test_each_configuration_module_imports_first_without_a_cycle(module):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True,
                          cwd=DEFAULT_PATH.parents[1])
    assert done.returncode == 0, done.stderr
