"""The offset-free MPC baseline: its QP keeps the bounds, its disturbance state removes the offset, it tracks on the emulator."""
import json
import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from host.control.config import DEFAULT_PATH, ControllerConfigError, config_from_dict, load_controller_config
from host.control.controllers import CONTROLLER_NAMES, make_controller
from host.control.mpc import MpcController, discretised
from host.control.mpc_qp import SpeedPlanQp
from host.control.observer import WheelObserver
from host.control.wheel_model import WheelModel
from host.eval.runner import run_case
from host.robot import load_robot

ROBOT = load_robot()
CFG = load_controller_config()
NOMINAL = WheelModel.nominal(ROBOT)
DT_S = ROBOT.link.telemetry_period_s


def _qp(wheels=3, max_iter=200, tolerance=1e-4):
    a_d, b_d, _ = discretised(NOMINAL.a, NOMINAL.b, DT_S)
    return SpeedPlanQp(a_d, b_d, int(CFG["mpc.horizon_steps"]), wheels, 1.0 - NOMINAL.dead_zone,
                       CFG["mpc.move_weight"], max_iter, tolerance)


def test_the_plans_stay_within_the_servo_range_beyond_the_dead_zone():
    """References far beyond the top speed, both ways: every move of every plan at the bound, none past it."""
    qp = _qp()
    u_max = 1.0 - NOMINAL.dead_zone
    hold = NOMINAL.steady_command(0.1)
    moves, converged = qp.solve([0.0, 0.2, 0.1], [0.0, 0.01, 0.0], [5.0, -5.0, 0.1], [0.0, 0.0, hold])
    assert converged
    assert np.all(np.abs(qp.plan) <= u_max + 1e-9)
    assert moves[0] == pytest.approx(u_max, abs=1e-3) and moves[1] == pytest.approx(-u_max, abs=1e-3)
    # A wheel at its reference under the command that holds it keeps that command, well inside the bounds.
    assert moves[2] == pytest.approx(hold, abs=1e-3)


def test_a_solver_out_of_its_budget_falls_back_to_the_last_plan_shifted_and_counts_it():
    qp = _qp(max_iter=200)
    qp.solve([0.0] * 3, [0.0] * 3, [0.3, -0.2, 0.1], [0.0] * 3)
    before = qp.plan.reshape(3, -1).copy()
    starved = _qp(max_iter=1, tolerance=1e-7)
    starved.plan = qp.plan.copy()
    moves, converged = starved.solve([0.05, -0.03, 0.01], [0.0] * 3, [0.3, -0.2, 0.1], list(before[:, 0]))
    assert not converged and starved.fallbacks == 1
    assert moves == pytest.approx(list(before[:, 1]))


def _steady_error(bias_noise_m_s3: float) -> float:
    """One wheel, 40 % weaker than the model and against a constant load, under the MPC with the
    observer on quantised travel: the mean speed error over the last second of four."""
    qp = _qp(wheels=1)
    _, _, g = discretised(NOMINAL.a, NOMINAL.b, DT_S)
    observer = WheelObserver(ROBOT.meters_per_count, bias_noise_m_s3=bias_noise_m_s3)
    observer.reset(0.0)
    a_true, b_true, load_m_s2 = NOMINAL.a, 0.6 * NOMINAL.b, -0.8
    v = s = u = 0.0
    r, errors = 0.25, []
    for k in range(int(4.0 / DT_S)):
        e = math.exp(a_true * DT_S)
        v_ss = -(b_true * u + load_m_s2) / a_true
        s += v_ss * DT_S + (v - v_ss) * (e - 1.0) / a_true
        v = v_ss + (v - v_ss) * e
        observer.predict(DT_S, NOMINAL.a, NOMINAL.b, u)
        observer.correct(math.floor(s / ROBOT.meters_per_count) * ROBOT.meters_per_count, DT_S)
        (u,), _ = qp.solve([observer.v], [observer.w * g], [r], [u])
        if k * DT_S >= 3.0:
            errors.append(r - v)
    return float(np.mean(errors))


def test_against_a_weak_motor_and_a_load_the_disturbance_state_leaves_no_steady_offset():
    """Measured: 0.04 mm/s; without the disturbance state (bias noise 0) the same loop settles 9 cm/s short."""
    assert abs(_steady_error(CFG["mpc.disturbance_noise_m_s3"])) < 0.003
    assert abs(_steady_error(0.0)) > 0.02


def _rms_cm(controller: str, disturbance: str) -> float:
    metrics, _, _ = run_case(controller, "ellipse", disturbance, ROBOT, CFG, seed=1)
    return metrics["rms_xtrack_cm"]


def test_on_the_emulator_the_weak_motor_ellipse_is_tracked_better_than_by_the_pid():
    """Measured on seed 1 (open floor): MPC 0.32 cm (0.42 with the reference held over the horizon), PID 1.15 cm, open loop 24.9 cm."""
    mpc = _rms_cm("mpc", "gain-40%")
    assert mpc < 0.05 * _rms_cm("open", "gain-40%")
    assert mpc < 0.7 * _rms_cm("pid", "gain-40%")


def test_mpc_is_selectable_by_name_and_kiwi_run_drives_with_it():
    assert "mpc" in CONTROLLER_NAMES and isinstance(make_controller("mpc", ROBOT, CFG), MpcController)
    result = subprocess.run([sys.executable, "-m", "host.cli", "run", "--port", "emu://empty", "--controller", "mpc",
                             "--trajectory", "line", "--json"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["controller"] == "mpc" and report["arrived"] and report["rms_xtrack_cm"] < 1.0


@pytest.mark.parametrize("key, value, expect", [
    ("horizon_steps", 2.5, "mpc.horizon_steps = 2.5 must be a whole number"),
    ("horizon_steps", 1, "mpc.horizon_steps = 1 is out of range 2-100 steps"),
    ("disturbance_noise_m_s3", 0.0, "mpc.disturbance_noise_m_s3 = 0 is out of range"),
    ("tolerance", 0.5, "mpc.tolerance = 0.5 is out of range"),
])
def test_bad_mpc_settings_are_refused_with_one_line(key, value, expect):
    data = tomllib.loads(DEFAULT_PATH.read_text())
    data["mpc"][key] = value
    with pytest.raises(ControllerConfigError) as info:
        config_from_dict(data, "controller.toml")
    assert expect in str(info.value) and "\n" not in str(info.value)
