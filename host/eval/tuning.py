"""The same automated search for every controller's free parameters: Optuna's TPE on training seeds.

Each controller is given the same budget of evaluations, the first of them its hand-set values,
so the search can only keep them or find better on the training cases. The objective is the mean
log RMS cross-track error over the training cases (a geometric mean: each case counts by its
ratio, so the figure eight's larger errors do not outweigh the line's). The outer loop's gains are
shared by every controller and stay out of every search (the comparison is of the wheel loops).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from host.control.config import DEFAULT_PATH, config_from_dict, flatten, read_tables

# key -> (low, high, log scale, integer). Each controller's own keys (the ones only it reads,
# host/control/*.py); every range lies within config.py's and holds the hand-set value.
SEARCH_SPACES = {
    "fapc": {
        "adaptation.gamma_a": (30.0, 3000.0, True, False),
        "adaptation.gamma_b": (300.0, 10000.0, True, False),
        "adaptation.leakage": (0.01, 2.0, True, False),
        "adaptation.residual_weight_s": (0.0, 0.6, False, False),
        "feedback.ke": (1.0, 30.0, True, False),
        "feedback.ki": (0.5, 60.0, True, False),
        "reference.time_constant_s": (0.03, 0.15, True, False),
    },
    "pid": {
        "pid.kp": (0.2, 6.0, True, False),
        "pid.ki": (0.5, 40.0, True, False),
        "pid.kd": (0.0, 0.05, False, False),
        "pid.integral_limit": (0.1, 1.0, False, False),
    },
    "pdc": {
        "pdc.decay_rate": (0.5, 20.0, True, False),
    },
    "mpc": {
        "mpc.horizon_steps": (8, 40, False, True),
        "mpc.move_weight": (0.001, 1.0, True, False),
        "mpc.disturbance_noise_m_s3": (0.3, 30.0, True, False),
    },
    "mrac": {
        "mrac.gamma": (2.0, 60.0, True, False),
        "mrac.time_constant_s": (0.02, 0.12, True, False),
        "mrac.sigma": (0.01, 1.0, True, False),
    },
}
# A run's RMS error counts at most this in the objective: a run that diverges is bad enough.
RMS_CAP_CM = 100.0


@dataclass(frozen=True)
class TrainingSet:
    scenarios: tuple[str, ...] = ("line", "ellipse", "figure8", "hand-drawn")
    disturbances: tuple[str, ...] = ("none", "combined-40%", "combined+40%")
    seeds: tuple[int, ...] = (1001, 1002)  # never in a reported table (kiwi eval's seeds are 1-50 by default)
    world: str = "lab"

    def cases(self):
        return [(s, d, seed) for s in self.scenarios for d in self.disturbances for seed in self.seeds]


@dataclass
class TuningResult:
    controller: str
    hand_set: dict            # the search's keys at their hand-set values
    best: dict                # the best trial's values (the hand-set ones when the search did no better)
    hand_set_objective: float
    best_objective: float
    trials: int
    history: list = field(default_factory=list)  # (trial number, objective, values)
    failed_runs: int = 0      # runs that raised (an infeasible LMI, a diverging run), counted at the cap

    @property
    def improved(self) -> bool:
        return self.best_objective < self.hand_set_objective


def base_data(path=None) -> dict:
    """The config file as nested tables (the values the search starts from)."""
    return read_tables(path)


def with_values(data: dict, values: dict) -> dict:
    """A copy of the nested tables with "table.key" values replaced."""
    out = {table: dict(body) for table, body in data.items()}
    for key, value in values.items():
        table, _, name = key.partition(".")
        out[table][name] = value
    return out


def load_tuned(overlay_path, controller: str, base_path=None):
    """The base config (default config/controller.toml) with `controller`'s tuned overlay laid over
    it; ControllerConfigError (one line) if the overlay holds a key outside the controller's search."""
    from host.control.config import ControllerConfigError

    values = flatten(read_tables(overlay_path), str(overlay_path))
    for key in values:
        if key not in SEARCH_SPACES.get(controller, {}):
            raise ControllerConfigError(f"{overlay_path}: {key} is not one of {controller}'s tuned keys")
    return config_from_dict(with_values(base_data(base_path), values), f"{base_path or DEFAULT_PATH} + {overlay_path}")


def case_objective(rms_cm: list[float]) -> float:
    """Mean log of the capped RMS errors (a run that raised counts as the cap)."""
    return sum(math.log(max(1e-3, min(RMS_CAP_CM, r))) for r in rms_cm) / len(rms_cm)


def _evaluate(args):
    """One training run in a worker: (its RMS cross-track error in cm, None), or (the cap, the
    reason) if the trial's values made it fail."""
    import warnings

    import numpy as np

    from host.control.pdc import synthesize
    from host.eval.runner import run_case
    from host.robot import load_robot

    warnings.filterwarnings("ignore")
    controller, scenario, disturbance, seed, data, robot_path, world = args
    try:
        cfg = config_from_dict(data, "<trial>")
        robot = load_robot(robot_path)
        gains = synthesize(robot, cfg)[0] if controller == "pdc" else None
        metrics, _, _ = run_case(controller, scenario, disturbance, robot, cfg, seed, gains, world=world)
        rms = metrics["rms_xtrack_cm"]
        return (rms, None) if math.isfinite(rms) else (RMS_CAP_CM, "not finite")
    # What a trial's values can cause (an infeasible LMI is a ValueError, a diverging run an
    # arithmetic or linear-algebra error): the worst score, counted; any other error is a fault
    # of the code and stops the search.
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return RMS_CAP_CM, f"{type(exc).__name__}: {exc}"


def _suggest(trial, space: dict) -> dict:
    values = {}
    for key, (low, high, log, integer) in space.items():
        if integer:
            values[key] = trial.suggest_int(key, int(low), int(high), log=log)
        else:
            values[key] = trial.suggest_float(key, low, high, log=log)
    return values


def tune(controller: str, pool, trials: int, training: TrainingSet = TrainingSet(), data: dict | None = None,
         robot_path=None, sampler_seed: int = 1, on_trial=None) -> TuningResult:
    """Search `controller`'s space for `trials` evaluations (the first: the hand-set values), each
    evaluation all of `training`'s cases run through `pool` (a multiprocessing pool)."""
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    space = SEARCH_SPACES[controller]
    data = data if data is not None else base_data()
    hand_set = {key: data[key.partition(".")[0]][key.partition(".")[2]] for key in space}
    sampler = optuna.samplers.TPESampler(seed=sampler_seed, multivariate=True, n_startup_trials=min(10, trials))
    study = optuna.create_study(direction="minimize", sampler=sampler)
    study.enqueue_trial({k: (int(v) if space[k][3] else float(v)) for k, v in hand_set.items()})
    history = []
    failed = [0]

    def objective(trial):
        values = _suggest(trial, space)
        trial_data = with_values(data, values)
        jobs = [(controller, s, d, seed, trial_data, robot_path, training.world) for s, d, seed in training.cases()]
        runs = list(pool.map(_evaluate, jobs))
        failed[0] += sum(reason is not None for _, reason in runs)
        score = case_objective([rms for rms, _ in runs])
        history.append((trial.number, score, values))
        if on_trial is not None:
            on_trial(controller, trial.number, score, min(h[1] for h in history))
        return score

    study.optimize(objective, n_trials=trials)
    hand_set_objective = history[0][1]
    best = study.best_trial
    best_values = dict(hand_set) if best.value >= hand_set_objective else {k: best.params[k] for k in space}
    return TuningResult(controller, hand_set, best_values, hand_set_objective, min(best.value, hand_set_objective),
                        trials, history, failed[0])
