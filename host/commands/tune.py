"""`kiwi tune`: every controller's free parameters by the same search and budget; one config file each."""
from __future__ import annotations

import sys

from host.commands import CliError
from host.commands.common import output_folder


def add_parser(subparsers):
    from host.eval.tuning import SEARCH_SPACES, TrainingSet

    default = TrainingSet()
    parser = subparsers.add_parser(
        "tune", help="tune the controllers' parameters on training seeds",
        description="Search each controller's own parameters with Optuna's TPE, the same budget for every one, "
                    "on training cases (the lab, seeds kiwi eval's tables do not use), and write one overlay "
                    "per controller (its searched keys, laid over the config by `kiwi eval --tuned DIR`).")
    parser.add_argument("--controllers", default=",".join(SEARCH_SPACES),
                        help=f"comma-separated of {', '.join(SEARCH_SPACES)} (default all)")
    parser.add_argument("--trials", type=int, default=40, help="evaluations per controller (default 40), 2-1000")
    parser.add_argument("--training-seeds", default=",".join(map(str, default.seeds)), metavar="LIST",
                        help=f"comma-separated seeds of the training runs (default {','.join(map(str, default.seeds))})")
    parser.add_argument("--scenarios", default=",".join(default.scenarios),
                        help=f"the training paths (default {','.join(default.scenarios)})")
    parser.add_argument("--disturbances", default=",".join(default.disturbances),
                        help=f"the training disturbances (default {','.join(default.disturbances)})".replace("%", "%%"))
    parser.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    parser.add_argument("--sampler-seed", type=int, default=1, help="the search's own seed (default 1)")
    parser.add_argument("--controller-config", default=None, metavar="FILE",
                        help="the config the search starts from and lays its values over (default "
                             "config/controller.toml, whose baselines' values are this search's own: to repeat it "
                             "from the hand-set ones, `git show 5a62053:config/controller.toml > hand-set.toml`)")
    parser.add_argument("--robot", default=None, metavar="FILE")
    parser.add_argument("--out", default="config/tuned", help="directory for the overlays CONTROLLER.toml (default config/tuned)")
    parser.set_defaults(func=run)
    return parser


def _seeds(text: str) -> tuple[int, ...]:
    from host.commands.eval import MAX_SEED

    try:
        seeds = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise CliError(f"--training-seeds {text!r} must be comma-separated whole numbers") from None
    if not seeds or any(not 1 <= s <= MAX_SEED for s in seeds):
        raise CliError(f"--training-seeds must be 1 or more seeds within 1-{MAX_SEED}")
    return seeds


def run(args) -> int:
    import math
    import multiprocessing

    from host.commands.eval import _pick
    from host.eval.cases import DISTURBANCES, SCENARIOS
    from host.eval.tuned_file import tuned_text
    from host.control.config import config_from_dict
    from host.eval.tuning import SEARCH_SPACES, TrainingSet, base_data, tune
    from host.robot import load_robot

    controllers = _pick(args.controllers, list(SEARCH_SPACES), "controller")
    training = TrainingSet(tuple(_pick(args.scenarios, list(SCENARIOS), "scenario")),
                           tuple(_pick(args.disturbances, list(DISTURBANCES), "disturbance")),
                           _seeds(args.training_seeds))
    if not 2 <= args.trials <= 1000 or not 1 <= args.jobs <= 16:
        raise CliError("--trials must be 2-1000 and --jobs 1-16")
    if not 0 <= args.sampler_seed <= 2**32 - 1:
        raise CliError(f"--sampler-seed {args.sampler_seed} must be within 0-{2**32 - 1}")
    out = output_folder("--out", args.out)
    data = base_data(args.controller_config)
    config_from_dict(data, args.controller_config or "config/controller.toml")  # a bad file: one line, now
    load_robot(args.robot)
    command = "kiwi tune " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["tune"] else "kiwi tune"

    def progress(controller, number, score, best):
        if sys.stderr.isatty():
            sys.stderr.write(f"\rtune {controller}: trial {number + 1}/{args.trials}, best {best:.4f}   ")

    print(f"training: {len(training.cases())} runs an evaluation, {args.trials} evaluations a controller")
    with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
        for controller in controllers:
            result = tune(controller, pool, args.trials, training, data, robot_path=args.robot,
                          sampler_seed=args.sampler_seed, on_trial=progress)
            if sys.stderr.isatty():
                sys.stderr.write("\n")
            path = out / f"{controller}.toml"
            path.write_text(tuned_text(result, training, command), encoding="utf-8")
            verdict = "tuned" if result.improved else "hand-set kept"
            gain = 100 * (1 - math.exp(result.best_objective - result.hand_set_objective))
            failed = f", {result.failed_runs} runs failed" if result.failed_runs else ""
            print(f"{controller:5} {verdict:14} objective {result.hand_set_objective:.4f} -> {result.best_objective:.4f} "
                  f"(geometric-mean RMS {gain:.1f} % lower{failed})  {path}")
    return 0
