"""Gain synthesis as the cloud runs it: validated inputs, their hash, and P of (17) with the PDC LMI gains."""
from __future__ import annotations

import hashlib
import json
import time


class GainsInputError(ValueError):
    """A robot description or controller configuration that does not validate; one line."""


def config_to_dict(cfg) -> dict:
    """A ControllerConfig back in config/controller.toml's structure (tables of keys)."""
    data: dict = {}
    for key, value in cfg.values.items():
        table, name = key.split(".", 1)
        data.setdefault(table, {})[name] = list(value) if isinstance(value, tuple) else value
    return data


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


def inputs_hash(robot, cfg) -> str:
    """sha256 of the validated inputs in canonical JSON: the robot computes the same from its own files."""
    canonical = json.dumps({"robot": robot.to_dict(), "controller": config_to_dict(cfg)}, sort_keys=True,
                           separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canonical.encode()).hexdigest()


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
