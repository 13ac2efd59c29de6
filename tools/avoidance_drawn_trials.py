"""Avoidance on seeded random drawn tracks in six sets (nominal, motors 40 % weak, 40 % strong; open floor, room): the issue's targets against the figures.

Usage: python tools/avoidance_drawn_trials.py [--trials 10] [--first 1] [--jobs 2] [--sets open/nominal,room/weak-40%]
       [--speed 0.5] [--json out/drawn-trials.json] [--plots out/drawn-worst] [--worst 10]
Each world (host/eval/drawn_worlds.py): a stroke of 3-8 m drawn as a person draws it (open,
closed or crossing itself) and loaded as a drawn file, 1-3 obstacles of radius 0.05-0.40 m on
it or beside it; the same world on open floor and in the walled room. Each run: FAPC with
avoidance through host.run on the emulator, its truth from the emulator's ground truth
(host/eval/drawn_runs.py); whether a way past existed (host/eval/way_past.py). Prints each set's
figures and targets, the worst worlds by seed, the planner's time per cycle (wall clock, on a
shared machine: tools/bench_planning.py judges that target alone on it), and writes a JSON.
"""
import argparse
import json
import multiprocessing
import pathlib
import statistics
import sys
import tempfile
import time
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

from host.eval.drawn_benchmark import SETS, quantile, set_figures, trial, verdict  # noqa: E402

_WORKER = {}


def _init_worker(speed_m_s: float, reach_m):
    import sim_device
    from host.control.config import load_controller_config
    from host.eval.way_past import detour_reach_m
    from host.robot import load_robot

    warnings.filterwarnings("ignore")
    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    _WORKER.update(robot=robot, cfg=cfg, speed=speed_m_s, reach=reach_m if reach_m is not None else detour_reach_m(cfg),
                   tmp=tempfile.TemporaryDirectory())


def _run_one(task):
    set_name, seed = task
    trial_set = next(s for s in SETS if s.name == set_name)
    w = _WORKER
    return trial(trial_set, seed, pathlib.Path(w["tmp"].name), w["robot"], w["cfg"], w["speed"], w["reach"])


def _parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10, help="worlds per set")
    parser.add_argument("--first", type=int, default=1, help="the first world's seed")
    parser.add_argument("--jobs", type=int, default=2, help="parallel processes")
    parser.add_argument("--sets", default=",".join(s.name for s in SETS), help="comma-separated set names")
    parser.add_argument("--speed", type=float, default=0.5, help="cruise speed, m/s")
    parser.add_argument("--reach", type=float, default=None,
                        help="the way-past corridor's half-width, m (default: avoidance.max_offset_m + 0.4)")
    parser.add_argument("--json", default="out/drawn-trials.json")
    parser.add_argument("--plots", default=None, help="a directory for plots of the worst worlds")
    parser.add_argument("--worst", type=int, default=10, help="worst worlds listed (and plotted, up to 6 seeds)")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.sets.split(",") if n.strip()]
    unknown = [n for n in names if n not in {s.name for s in SETS}]
    if unknown:
        parser.exit(2, f"avoidance_drawn_trials: unknown set {unknown[0]} (known: {', '.join(s.name for s in SETS)})\n")
    if args.trials < 1 or args.jobs < 1 or not 0 < args.speed <= 0.5:
        parser.exit(2, "avoidance_drawn_trials: --trials and --jobs must be at least 1, --speed within 0-0.5 m/s\n")
    args.sets = [s for s in SETS if s.name in names]
    return args


def _print_set(trial_set, results):
    summary = set_figures(trial_set, results)
    f = summary["figures"]
    print(f"\n{trial_set.name}: {f['runs']} runs, {f['with_way_past']} with a way past; arrived {f['arrived_all']}, "
          f"stopped {f['stopped']} ({f['stopped_with_way_past']} of them with a way past); min clearance "
          f"{f['min_clearance_cm']:.1f} cm; {f['rejoins']} rejoins, 95th percentile {f['rejoin_p95_cm']:.2f} cm; "
          f"{f['skipped_runs']} runs skipped track ({f['skipped_by_estimate_runs']} by the robot's own estimate); "
          f"median run {f['median_duration_s']:.1f} s")
    for name, t in summary["targets"].items():
        print(f"  {'met ' if t['met'] else 'NOT '} {name}: {t['figure']}")
    return summary


def _plot_worst(worst, directory: pathlib.Path, args):
    """The worst worlds run again (the runs are deterministic per seed), each drawn to a PNG."""
    import sim_device
    from host.control.config import load_controller_config
    from host.eval.way_past import detour_reach_m
    from host.plot import plot_run
    from host.robot import load_robot

    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    directory.mkdir(parents=True, exist_ok=True)
    distinct = [r for k, r in enumerate(worst) if r["seed"] not in {w["seed"] for w in worst[:k]}]
    with tempfile.TemporaryDirectory() as tmp:
        for r in distinct[:6]:
            trial_set = next(s for s in SETS if s.name == r["set"])
            again = trial(trial_set, r["seed"], pathlib.Path(tmp), robot, cfg, args.speed,
                          args.reach if args.reach is not None else detour_reach_m(cfg), keep_record=True)
            out = directory / f"{r['set'].replace('/', '-')}-seed{r['seed']}.png"
            plot_run(out, again["record"], again["planner"], again["world"].world(), robot.body.radius_m,
                     f"{r['set']} seed {r['seed']} ({r['kind']}): {verdict(again)[1][:70]}")
            print(f"  plot {out}")


def main(argv=None):
    args = _parse(argv)
    tasks = [(s.name, seed) for s in args.sets for seed in range(args.first, args.first + args.trials)]
    started = time.perf_counter()
    with multiprocessing.Pool(args.jobs, _init_worker, (args.speed, args.reach)) as pool:
        results = []
        for result in pool.imap(_run_one, tasks, chunksize=1):
            results.append(result)
            if len(results) % max(1, len(tasks) // 10) == 0:
                print(f"  {len(results)}/{len(tasks)} runs, {time.perf_counter() - started:.0f} s", file=sys.stderr)
    wall_s = time.perf_counter() - started
    cycles = [us for r in results for us in r.pop("planner_us")]
    cpu = [us for r in results for us in r.pop("planner_cpu_us")]
    summaries = {s.name: _print_set(s, [r for r in results if r["set"] == s.name]) for s in args.sets}
    contacts = sum(r["collisions"] > 0 for r in results)
    print(f"\nall sets: {len(results)} runs, {contacts} with contact, {wall_s:.0f} s with {args.jobs} jobs "
          f"({wall_s * args.jobs / len(results):.1f} s of a process per run)")
    print(f"planner per cycle, {len(cycles)} cycles: wall clock median {statistics.median(cycles):.0f} us, "
          f"99.9th percentile {quantile(cycles, 0.999):.0f} us, max {max(cycles):.0f} us; thread cpu median "
          f"{statistics.median(cpu):.0f} us, 99.9th percentile {quantile(cpu, 0.999):.0f} us, max {max(cpu):.0f} us "
          "(targets <= 100 us and <= 1 ms alone on the machine: tools/bench_planning.py)")
    graded = sorted(((verdict(r), r) for r in results), key=lambda x: -x[0][0])
    worst = [r for (score, _), r in graded if score > 0][: args.worst]
    print(f"\nworst worlds ({sum(score > 0 for (score, _), _ in graded)} of {len(results)} runs miss a target):")
    for r in worst:
        print(f"  {r['set']:<17} seed {r['seed']:>4} ({r['kind']}, {len(r['obstacles'])} obstacles): {verdict(r)[1]}")
    no_way = [r for r in results if not r["way_past"]]
    if no_way:
        print(f"no way past in {len(no_way)} runs, e.g. seed {no_way[0]['seed']} ({no_way[0]['set']}): "
              f"{no_way[0]['no_way_reason']}")
    if args.json:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(dict(args=dict(trials=args.trials, first=args.first, speed_m_s=args.speed,
                                                  sets=[s.name for s in args.sets]),
                                        planner_us=dict(cycles=len(cycles), median=statistics.median(cycles),
                                                        p999=quantile(cycles, 0.999), max=max(cycles),
                                                        cpu_median=statistics.median(cpu),
                                                        cpu_p999=quantile(cpu, 0.999), cpu_max=max(cpu)),
                                        sets=summaries, runs=results, wall_s=wall_s), indent=1,
                                   default=lambda o: o.item() if hasattr(o, "item") else str(o)))
        print(f"wrote {path}")
    if args.plots and worst:
        _plot_worst(worst, pathlib.Path(args.plots), args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
