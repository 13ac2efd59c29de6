"""`kiwi eval`: controllers x scenarios x disturbances on the lockstep emulator; one table, plots, JSON."""
from __future__ import annotations

import json
import sys

from host.commands import CliError
from host.commands.common import load_world_option, output_folder

MAX_SEED = 2**31 - 1  # the emulator's seed is any non-negative int; kept within what every RNG takes


def add_parser(subparsers):
    from host.control.controllers import CONTROLLER_NAMES
    from host.eval.cases import CONTROLLERS, DISTURBANCES, SCENARIOS

    parser = subparsers.add_parser(
        "eval", help="evaluate the controllers on the emulator",
        description="Run every controller on every scenario under every disturbance, in lockstep on the "
                    "emulator, and print one table (RMS and max cross-track error against the ground truth, final "
                    "error, time, control effort, saturated samples, controller step time).")
    parser.add_argument("--controllers", default=",".join(CONTROLLERS),
                        help=f"comma-separated of {', '.join(CONTROLLER_NAMES)} (default {','.join(CONTROLLERS)})")
    parser.add_argument("--scenarios", default=",".join(SCENARIOS), help=f"comma-separated of {', '.join(SCENARIOS)}")
    parser.add_argument("--disturbances", default=",".join(DISTURBANCES),
                        help=f"comma-separated of {', '.join(DISTURBANCES)}".replace("%", "%%"))
    parser.add_argument("--world", default="lab",
                        help="the emulator's world: lab (default; a walled room: the pose is odometry corrected by "
                             "sonar echoes off its walls), empty (open floor: odometry alone), or a scenario file")
    parser.add_argument("--seeds", type=int, default=3, help="runs per case (default 3): seeds --first-seed onwards")
    parser.add_argument("--first-seed", type=int, default=1, metavar="N",
                        help=f"the first seed (default 1): seeds N..N+SEEDS-1, N within 1-{MAX_SEED}")
    parser.add_argument("--jobs", type=int, default=2, help="parallel processes (default 2)")
    parser.add_argument("--out", default="out/eval", help="directory for the plots and eval.json")
    parser.add_argument("--controller-config", default=None, metavar="FILE", help="default config/controller.toml")
    parser.add_argument("--tuned", default=None, metavar="DIR",
                        help="each controller's config from DIR/CONTROLLER.toml where there is one (kiwi tune writes "
                             "them; config/tuned), the --controller-config elsewhere; the table names each row's")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON document (the runs, the table with its intervals, the ratios) instead "
                             "of the table")
    parser.add_argument("--robot", default=None, metavar="FILE")
    parser.set_defaults(func=run)
    return parser


def _pick(text: str, known, what: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for n in names:
        if n not in known:
            raise CliError(f"unknown {what} {n!r}; known: {', '.join(known)}")
    if not names:
        raise CliError(f"no {what} given")
    return names


def _job(args):
    import warnings

    from host.eval.runner import run_case
    from host.robot import load_robot

    warnings.filterwarnings("ignore")
    controller, scenario, disturbance, seed, robot_path, source, gains, world, first = args
    metrics, record, _ = run_case(controller, scenario, disturbance, load_robot(robot_path),
                                  _config(controller, source), seed, gains, world=world)
    metrics["config"] = _config_name(source)
    return metrics, (record if first else None)


def _config(controller, source):
    """source: (base config path or None, tuned overlay path or None)."""
    from host.control.config import load_controller_config
    from host.eval.tuning import load_tuned

    base, overlay = source
    return load_controller_config(base) if overlay is None else load_tuned(overlay, controller.partition("-")[0], base)


def _config_name(source) -> str:
    from pathlib import Path

    from host.control.config import DEFAULT_PATH

    def name(path):
        path = Path(path or DEFAULT_PATH).resolve()
        try:
            return str(path.relative_to(DEFAULT_PATH.parents[1]))
        except ValueError:
            return str(path)

    base, overlay = source
    return name(base) + (f" + {name(overlay)}" if overlay else "")


def _config_sources(controllers, default, tuned) -> dict:
    """Each controller's (base, overlay): the --controller-config, with DIR/NAME.toml from --tuned
    laid over it where there is one (FAPC's variants take FAPC's)."""
    from pathlib import Path

    if tuned is None:
        return {c: (default, None) for c in controllers}
    folder = Path(tuned)
    if not folder.is_dir():
        raise CliError(f"--tuned {tuned}: no such directory")
    sources = {}
    for c in controllers:
        candidate = folder / f"{c.partition('-')[0]}.toml"
        sources[c] = (default, str(candidate) if candidate.is_file() else None)
    return sources


def run(args) -> int:
    import multiprocessing

    from host.control.config import load_controller_config
    from host.control.pdc import synthesize
    from host.eval.cases import DISTURBANCES, SCENARIOS
    from host.eval.runner import world_map
    from host.control.controllers import CONTROLLER_NAMES
    from host.eval.table import aggregate, format_table, plot_paths, ratio_lines, ratios
    from host.robot import load_robot

    controllers = _pick(args.controllers, CONTROLLER_NAMES, "controller")
    scenarios = _pick(args.scenarios, list(SCENARIOS), "scenario")
    disturbances = _pick(args.disturbances, list(DISTURBANCES), "disturbance")
    if not 1 <= args.seeds <= 50 or not 1 <= args.jobs <= 16:
        raise CliError("--seeds must be 1-50 and --jobs 1-16")
    if not 1 <= args.first_seed <= MAX_SEED - args.seeds + 1:
        raise CliError(f"--first-seed {args.first_seed} must be within 1-{MAX_SEED - args.seeds + 1} "
                       f"(with --seeds {args.seeds})")
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    robot = load_robot(args.robot)
    load_controller_config(args.controller_config)
    sources = _config_sources(controllers, args.controller_config, args.tuned)
    configs = {c: _config(c, source) for c, source in sources.items()}  # a bad file: one line, before any run
    load_world_option("--world", args.world)
    world = args.world
    gains = synthesize(robot, configs["pdc"])[0] if "pdc" in controllers else None
    jobs = [(c, s, d, seed, args.robot, sources[c], gains, world, seed == seeds[0])
            for s in scenarios for d in disturbances for c in controllers for seed in seeds]
    out = output_folder("--out", args.out)
    results, records = [], {}
    with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
        for i, (metrics, record) in enumerate(pool.imap(_job, jobs), 1):
            results.append(metrics)
            if record is not None:
                records[(metrics["scenario"], metrics["disturbance"], metrics["controller"])] = record
            if sys.stderr.isatty():
                sys.stderr.write(f"\reval {i}/{len(jobs)}")
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    rows = aggregate(results)
    ratio_rows = ratios(rows, disturbances)
    focus = [d for d in disturbances if d.startswith(("combined", "no-slip"))] or disturbances
    where = (f"in {world}, localized against its walls" if world_map(world) is not None
             else f"in {world}, by odometry alone (no walls)")
    plots = []
    for d in disturbances:
        subset = {(s, c): rec for (s, dd, c), rec in records.items() if dd == d}
        if subset:
            plots.append(str(plot_paths(out, subset, f"eval {d}")))
    document = dict(world=world, localized=world_map(world) is not None, seeds=list(seeds), configs=
                    {c: _config_name(source) for c, source in sources.items()}, results=results, table=rows, ratios=ratio_rows,
                    plots=plots)
    (out / "eval.json").write_text(json.dumps(document, default=str, indent=1))
    if args.json:
        print(json.dumps(document, default=str))
        return 0
    print(format_table(rows))
    which = f"mean of seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"seed {seeds[0]}"
    print(f"\n{where}; {which}, the 95% interval of the mean by Student's t; cross-track error is the distance "
          "of the ground-truth position from the reference path; time is when the robot settled within 3 cm of the "
          "end (or the run's length).")
    print("\nFAPC against the best baseline (RMS cross-track; the interval: a paired bootstrap over the seeds):")
    for line in ratio_lines([r for r in ratio_rows if r["disturbance"] in focus]):
        print("  " + line)
    print(f"\nwrote {out / 'eval.json'} and {len(plots)} plots in {out}")
    return 0
