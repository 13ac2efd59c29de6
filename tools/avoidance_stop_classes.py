"""The safe stops of drawn-track worlds with a way past, by reason and by how far the planner's obstacle estimate was from the truth.

Usage: python tools/avoidance_stop_classes.py [--trials 40] [--first 1] [--sets open/nominal,room/nominal] [--list]
Each world is run as tools/avoidance_drawn_trials.py runs it (one process); at the stop the planner's
obstacles are kept and the one the reason names (or the nearest to the robot) is matched to the
world's true circles: its radius against the truth, its centre's error, and how many true circles
its disc covers (two or more: neighbours merged into one estimate). Prints the classes with counts.
"""
import argparse
import collections
import math
import pathlib
import re
import sys
import tempfile
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

from host.eval.drawn_benchmark import SETS, CpuTimedPlanner, trial  # noqa: E402

OVERSIZED_M = 0.05  # an estimate this much larger than its obstacle counts as oversized
CENTRE_OFF_M = 0.10


class StopSnapshotPlanner(CpuTimedPlanner):
    """The benchmark's planner, with its obstacles and pose kept at the first stop."""

    def _stop(self, t, pose, reason):
        if not self.stopped:
            self.at_stop = dict(pose=tuple(pose[:2]), reason=reason,
                                obstacles=[(o.x_m, o.y_m, o.radius_m, len(o.points)) for o in self.obstacles])
        super()._stop(t, pose, reason)


def reason_kind(reason: str) -> str:
    if "would leave the track by" in reason:
        bound = re.search(r"that the (.*) allows", reason).group(1)
        return "blocked: offset over " + ("max_offset_m" if "max_offset" in bound else
                                          "an echo beside the track" if "echo" in bound else bound)
    for key, kind in (("echo at", "blocked: echo ahead on the detour"), ("beside it,", "blocked: echo beside the detour"),
                      ("no room to detour", "no room before the end"), ("within the keep-out", "end within the keep-out"),
                      ("too close to pass", "too close to pass"), ("fits the track's curve", "no detour fits the curve"),
                      ("m from the", "detour meets a mapped wall"), ("beyond the planner", "beyond the planner's reach")):
        if key in reason:
            return kind
    return reason.split(":")[0]


def estimate_class(snapshot, circles) -> tuple[str, dict]:
    """How the estimate the stop was about compares with the true circles."""
    named = re.search(r"obstacle at \((-?[\d.]+), (-?[\d.]+)\)", snapshot["reason"])
    obstacles = snapshot["obstacles"]
    if not obstacles:
        return "no estimate", {}
    if named:
        xy = (float(named.group(1)), float(named.group(2)))
    else:
        xy = snapshot["pose"]
    est = min(obstacles, key=lambda o: math.dist(o[:2], xy) - o[2])
    covered = [c for c in circles if math.dist(est[:2], c[:2]) < est[2] + c[2] - 0.02 and
               math.dist(est[:2], c[:2]) + c[2] > 0.02]
    true = min(circles, key=lambda c: math.dist(est[:2], c[:2]) - c[2])
    info = dict(est_r=est[2], true_r=true[2], centre_err=math.dist(est[:2], true[:2]), echoes=est[3],
                covered=len(covered))
    if len(covered) >= 2:
        return "merged: one estimate over two or more obstacles", info
    if est[2] - true[2] > OVERSIZED_M:
        return "oversized (estimate > truth + 5 cm)", info
    if info["centre_err"] > CENTRE_OFF_M:
        return "centre off > 10 cm", info
    return "estimate fair", info


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--first", type=int, default=1)
    parser.add_argument("--sets", default="open/nominal,room/nominal")
    parser.add_argument("--list", action="store_true", help="one line per stop")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.sets.split(",") if n.strip()]
    unknown = [n for n in names if n not in {s.name for s in SETS}]
    if unknown or args.trials < 1:
        parser.exit(2, f"avoidance_stop_classes: unknown set {unknown[0]}\n" if unknown else
                    "avoidance_stop_classes: --trials must be at least 1\n")
    import sim_device
    from host.control.config import load_controller_config
    from host.eval.way_past import detour_reach_m
    from host.robot import load_robot

    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    reach = detour_reach_m(cfg)
    by_reason, by_estimate, joint = collections.Counter(), collections.Counter(), collections.Counter()
    over = []
    with tempfile.TemporaryDirectory() as tmp:
        for trial_set in (s for s in SETS if s.name in names):
            for seed in range(args.first, args.first + args.trials):
                r = trial(trial_set, seed, pathlib.Path(tmp), robot, cfg, 0.5, reach, StopSnapshotPlanner, True)
                if not (r["way_past"] and r["stopped"]):
                    continue
                snap = r["planner"].at_stop
                kind = reason_kind(snap["reason"])
                est, info = estimate_class(snap, [tuple(c) for c in r["obstacles"]])
                by_reason[kind] += 1
                by_estimate[est] += 1
                joint[(kind, est)] += 1
                if info:
                    over.append(info["est_r"] - info["true_r"])
                if args.list:
                    detail = (f"est r {info['est_r']:.2f} (true {info['true_r']:.2f}), centre off "
                              f"{info['centre_err']:.2f} m, {info['echoes']} echoes, covers {info['covered']}"
                              if info else "")
                    print(f"{trial_set.name} {seed}: {kind} | {est} | {detail} | {snap['reason']}")
    total = sum(by_reason.values())
    print(f"\n{total} safe stops in worlds with a way past")
    print("by reason:")
    for k, n in by_reason.most_common():
        print(f"  {n:4d}  {k}")
    print("by the estimate of the obstacle the stop was about:")
    for k, n in by_estimate.most_common():
        print(f"  {n:4d}  {k}")
    print("reason x estimate:")
    for (k, e), n in joint.most_common():
        print(f"  {n:4d}  {k} | {e}")
    if over:
        over.sort()
        print(f"estimate minus true radius: median {over[len(over) // 2]:+.3f} m, range {over[0]:+.3f} to {over[-1]:+.3f} m")


if __name__ == "__main__":
    main()
