"""Avoidance on seeded random obstacle placements near a straight track: prints each trial's outcome.

Usage: python tools/avoidance_trials.py [--trials 12] [--first 1] [--disturbed [--disturbance NAME]] [--room]
Each trial: 1-3 circles of radius 0.10-0.20 m within 0.25 m of the line 0 -> 4 m; FAPC with
avoidance at 0.5 m/s (host/eval/avoidance_runs.py). Reports collisions, minimum clearance,
arrival or the stop's reason. An arrival is the ground truth within 3 cm of the track's end
(host/eval/metrics.py); a run that ends without a stop but further away is counted apart. --disturbed: under the combined disturbances with the motors 40 %
weak, or the disturbance named by --disturbance (host/eval/cases.py). --room: inside the walls of scenarios/two_obstacles_lab.toml, the
pose localized against them (the map holds the walls, not the obstacles).
"""
import argparse
import pathlib
import sys
import tempfile
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

import sim_device  # noqa: E402
from host.control.config import load_controller_config  # noqa: E402
from host.eval.avoidance_runs import avoidance_run, random_world  # noqa: E402
from host.eval.cases import DISTURBANCES  # noqa: E402
from host.robot import load_robot  # noqa: E402
from host.world.load import load_world  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--first", type=int, default=1, help="the first world's seed (201: worlds 201-400 with --trials 200)")
    parser.add_argument("--disturbed", action="store_true")
    parser.add_argument("--disturbance", default=None, choices=sorted(DISTURBANCES),
                        help="the disturbance of --disturbed (default combined-40%%); given, it implies --disturbed")
    parser.add_argument("--room", action="store_true")
    args = parser.parse_args(argv)
    args.disturbed = args.disturbed or args.disturbance is not None
    args.disturbance = args.disturbance or "combined-40%"
    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    bad = arrived = unstopped = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.first, args.first + args.trials):
            world = random_world(pathlib.Path(tmp), seed, args.room)
            room = load_world(world) if args.room else None
            r = avoidance_run(world, seed, args.disturbed, robot, cfg, room=room, disturbance=args.disturbance)
            ok = r["collisions"] == 0 and (r["ended_without_stop"] or r["stopped"])
            bad += not ok
            arrived += r["arrived"]
            unstopped += r["ended_without_stop"]
            outcome = (f"arrived ({r['end_error_cm']:.1f} cm from the end)" if r["arrived"]
                       else f"stopped: {r['stopped']}" if r["stopped"]
                       else f"ended without a stop {r['end_error_cm']:.1f} cm from the end (not an arrival)")
            print(f"trial {seed:2}: {'ok ' if ok else 'BAD'} collisions {r['collisions']}, clearance "
                  f"{r['clearance_cm']:5.1f} cm, {r['detours']} detours, {outcome}, planner max {r['planner_max_us']:.0f} us"
                  + (f", rejoins {', '.join(f'{e:.2f}' for e in r['rejoin_cm'])} cm" if r["rejoin_cm"] else ""))
    print(f"{args.trials - bad}/{args.trials} trials without collision, ending in a reasoned stop or its "
          f"reference's end; {arrived} arrived (truly within 3 cm of the end), {unstopped} ended without a stop")
    return 0


if __name__ == "__main__":
    sys.exit(main())
