"""Gain synthesis as the cloud runs it: validated inputs, then P of (17) and the PDC LMI gains in a worker."""
from __future__ import annotations

import time

from host.cloud.shared.control_wire import inputs_hash


class GainsInputError(ValueError):
    """A robot description or controller configuration that does not validate; one line."""


def validated(robot_dict, cfg_dict):
    """(Robot, ControllerConfig) from request data; the service's default controller.toml when cfg_dict is None."""
    from host.control.config import ControllerConfigError, config_from_dict, load_controller_config
    from host.robot import RobotConfigError, robot_from_dict

    try:
        robot = robot_from_dict(robot_dict, "robot")
    except RobotConfigError as exc:
        raise GainsInputError(" ".join(str(exc).split())) from None
    try:
        cfg = load_controller_config() if cfg_dict is None else config_from_dict(cfg_dict, "controller")
    except ControllerConfigError as exc:
        raise GainsInputError(" ".join(str(exc).split())) from None
    return robot, cfg


def compute_gains(robot_dict: dict, cfg_dict: dict | None) -> dict:
    """Runs in a worker process. Raises GainsInputError, UnstableReferenceModel or LmiInfeasible (one line each)."""
    from host.control.lyapunov import lyapunov_p
    from host.control.pdc import STATE_BOX, synthesize

    robot, cfg = validated(robot_dict, cfg_dict)
    t0 = time.perf_counter()
    tau_m = cfg["reference.time_constant_s"]
    a_m, q = [[-1.0 / tau_m]], [[cfg["lyapunov.q"]]]
    p = lyapunov_p(a_m, q)
    t1 = time.perf_counter()
    gains, p_pdc = synthesize(robot, cfg)
    t2 = time.perf_counter()
    return {
        "inputs_sha256": inputs_hash(robot, cfg),
        "lyapunov": {"a_m": a_m, "q": q, "p": p.tolist(), "solve_s": t1 - t0},
        "pdc": {"gains": [list(k) for k in gains], "p": p_pdc.tolist(), "decay_rate": cfg["pdc.decay_rate"],
                "state_box": list(STATE_BOX), "rules": len(cfg.fuzzy_centers), "solve_s": t2 - t1},
        "synthesis_s": t2 - t0,
    }


def warm_up() -> float:
    """Imports cvxpy and solves once, so a fresh worker's first request does not pay for it."""
    from host.control.config import load_controller_config
    from host.control.pdc import synthesize
    from host.robot import load_robot

    t0 = time.perf_counter()
    synthesize(load_robot(), load_controller_config())
    return time.perf_counter() - t0
