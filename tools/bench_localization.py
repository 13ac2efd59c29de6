"""Sonar localization in the walled lab: tracking with and without it, the pose at rest, the creep learnt, its cost.

Prints figures; asserts nothing. Usage: python tools/bench_localization.py [--seeds 3] [--controller fapc]
For each scenario and disturbance, the controller runs in scenarios/lab.toml with its pose
localized against the walls and again on odometry alone (the same seed, the same world). The
pose error is taken at rest at the end (the truth is the emulator's; while the robot moves, the
sample's age makes any pose look behind it).
"""
import argparse
import math
import pathlib
import statistics
import sys
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

from host.control.config import load_controller_config  # noqa: E402
from host.eval.runner import run_case  # noqa: E402
from host.robot import load_robot  # noqa: E402


def end_error_cm(row, x, y) -> float:
    return 100 * math.hypot(row[x] - row["true_x_m"], row[y] - row["true_y_m"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--controller", default="fapc")
    parser.add_argument("--scenarios", default="line,ellipse,figure8,hand-drawn")
    parser.add_argument("--disturbances", default="combined-40%,combined+40%,none")
    args = parser.parse_args(argv)
    robot, cfg = load_robot(), load_controller_config()
    costs = []
    print(f"{args.controller} in scenarios/lab.toml, seeds 1-{args.seeds}; RMS cross-track against the ground truth")
    print(f"{'scenario':<11}{'disturbance':<15}{'localized':>10}{'odometry':>10}{'pose err at rest':>18}"
          f"{'odometry':>10}{'creep':>14}{'echoes used/out':>17}")
    for scenario in args.scenarios.split(","):
        for disturbance in args.disturbances.split(","):
            loc, odo, est_end, odo_end, creeps, used, out = [], [], [], [], [], 0, 0
            for seed in range(1, args.seeds + 1):
                m, record, _ = run_case(args.controller, scenario, disturbance, robot, cfg, seed, world="lab")
                alone, _, _ = run_case(args.controller, scenario, disturbance, robot, cfg, seed, world="lab",
                                       localize=False)
                loc.append(m["rms_xtrack_cm"])
                odo.append(alone["rms_xtrack_cm"])
                last = record.rows[-1]
                est_end.append(end_error_cm(last, "x_m", "y_m"))
                odo_end.append(end_error_cm(last, "odometry_x_m", "odometry_y_m"))
                creeps.append(record.localizer.creep)
                used, out = used + record.localizer.used, out + record.localizer.rejected
                costs.extend(record.localizer_us)
            print(f"{scenario:<11}{disturbance:<15}{statistics.mean(loc):>8.2f}cm{statistics.mean(odo):>8.2f}cm"
                  f"{max(est_end):>15.2f} cm{max(odo_end):>7.2f} cm{min(creeps):>7.3f}-{max(creeps):.3f}"
                  f"{used:>11}/{out}")
    costs.sort()
    print(f"\nlocalizer per control cycle: {costs[len(costs) // 2]:.0f} us median, "
          f"{costs[int(0.99 * len(costs))]:.0f} us p99, {costs[-1]:.0f} us max over {len(costs)} cycles")
    print("pose error at rest: the worst over the seeds (localized, then odometry); creep: the range learnt "
          "(the emulator's slip is 0.03 under the combined disturbances, 0 otherwise)")


if __name__ == "__main__":
    main()
