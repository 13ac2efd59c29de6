"""The least time the wheels allow for the path a demo run drove: why the 11 s cannot hold with weak motors.

Reads a `kiwi demo` JSON log (demo.json) and the robot description. Along the true path, each
stretch ds in direction theta asks of the busiest wheel f * v, where f = max_i |J_i(theta - h)|
is the busiest wheel's share of a unit translation at body heading h (docs/kinematics.md); that
wheel gives at most the motor gain times the no-load surface speed. Starting and ending at rest
under the acceleration limit, the fastest possible traversal of that same path is

    T >= integral ds / min(W / f, sqrt(2 a s), sqrt(2 a (L - s))),

a lower bound on any controller's time over it (turning, feedback headroom, the link's delay and
the cruise speed only add; a is the robot description's acceleration limit, or --accel). Printed for the headings the run had, for the heading held at 0 (sensor 1 along the
track, as in the paper), and for the best heading at every point (f = cos 30 deg, where no
sensor looks along the motion). Prints figures; asserts nothing.
Usage: python tools/time_bound.py out/demo-disturbed/demo.json [--accel 1.0]
"""
import argparse
import json
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from host.eval.cases import DISTURBANCES  # noqa: E402
from host.kinematics import Kinematics  # noqa: E402
from host.robot import load_robot  # noqa: E402


def busiest_share(kinematics, direction_rad: float) -> float:
    """The largest wheel speed a unit translation in this body-frame direction asks."""
    speeds = kinematics.wheel_speeds_from_body_twist(math.cos(direction_rad), math.sin(direction_rad), 0.0)
    return float(max(abs(s) for s in speeds))


def least_time(stretches, wheel_top_m_s: float, accel_m_s2: float) -> float:
    """stretches: (length, busiest share) along the path, in order. Over each stretch the time is
    at least the longest of: at the wheel's top speed, accelerating from the start (the exact
    integral of ds / sqrt(2 a s)), braking for the end; summed, a lower bound."""
    total = sum(ds for ds, _ in stretches)
    t, s = 0.0, 0.0
    root = lambda x: math.sqrt(2 * accel_m_s2 * max(x, 0.0))  # noqa: E731
    for ds, share in stretches:
        t += max(ds * share / wheel_top_m_s, (root(s + ds) - root(s)) / accel_m_s2,
                 (root(total - s) - root(total - s - ds)) / accel_m_s2)
        s += ds
    return t


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log", help="a kiwi demo JSON log (demo.json)")
    parser.add_argument("--accel", type=float, default=None,
                        help="acceleration limit, m/s^2 (default: limits.max_accel_m_s2 of config/robot.toml)")
    args = parser.parse_args(argv)
    try:
        log = json.loads(pathlib.Path(args.log).read_text())
        rows, disturbance = log["rows"], log["result"].get("disturbance", "combined-40%")
        gain = DISTURBANCES[disturbance].options.get("gain", 1.0)
    except (OSError, ValueError, KeyError) as exc:
        print(f"time_bound: {args.log}: not a kiwi demo log ({exc})", file=sys.stderr)
        return 2
    robot = load_robot()
    kinematics = Kinematics(robot)
    top = gain * robot.max_wheel_speed_m_s
    accel = robot.limits.max_accel_m_s2 if args.accel is None else args.accel
    if not accel > 0:
        print(f"time_bound: --accel {args.accel} must be > 0", file=sys.stderr)
        return 2
    run, held, best, length = [], [], [], 0.0
    best_share = busiest_share(kinematics, math.radians(30.0))
    for a, b in zip(rows, rows[1:]):
        ds = math.hypot(b["true_x_m"] - a["true_x_m"], b["true_y_m"] - a["true_y_m"])
        if ds < 1e-6:
            continue
        theta = math.atan2(b["true_y_m"] - a["true_y_m"], b["true_x_m"] - a["true_x_m"])
        run.append((ds, busiest_share(kinematics, theta - a["true_heading_rad"])))
        held.append((ds, busiest_share(kinematics, theta)))
        best.append((ds, best_share))
        length += ds
    if not run:
        print(f"time_bound: {args.log}: the run did not move", file=sys.stderr)
        return 2
    taken = log["result"].get("time_s") or log["result"].get("odometry_time_s")
    print(f"{args.log}: disturbance {disturbance} (motor gain {gain:g}: a wheel's top speed {top:.3f} m/s), "
          f"path {length:.2f} m, the run took {taken if taken is None else round(taken, 2)} s; "
          f"acceleration limit {accel:g} m/s^2")
    for label, stretches in (("with the run's own headings", run), ("with the heading held at 0 (sensor 1 along "
                             "the track)", held), ("with the best heading everywhere (no sensor along the motion)", best)):
        print(f"  least time {label}: {least_time(stretches, top, accel):.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
