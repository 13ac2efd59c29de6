"""The least time the wheels allow for the path a demo run drove: why the 11 s cannot hold with weak motors.

Reads a `kiwi demo` JSON log (demo.json) and the robot description. Along the true path, each
stretch ds in direction theta, the body at heading h turning by dh over it, asks of the busiest
wheel f * v, where f = max_i |J_i (cos(theta - h), sin(theta - h), dh / ds)| is the busiest
wheel's share of a unit translation (docs/kinematics.md; a turn adds L dh/ds to every wheel,
which can lower the busiest one). That wheel gives at most the motor gain times the no-load
surface speed W. Starting and ending at rest under the acceleration limit a, the fastest
traversal of that same path with that same heading profile is

    T >= integral ds / min(W / f, sqrt(2 a s), sqrt(2 a (L - s))):

feedback headroom, the link's delay and the cruise speed only add. a is the robot description's
acceleration limit (an assumption of trajectory planning, config/robot.toml), or --accel (the
floor's grip, mu g = 5.9 m/s^2, is the physical one). Printed for the run's own heading profile,
for the heading held at 0 (sensor 1 along the track, as in the paper), and for the body held
30 degrees off the motion (the least share without turning: two wheels at cos 30; then no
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


def busiest_share(kinematics, direction_rad: float, turn_per_m: float = 0.0) -> float:
    """The largest wheel speed a unit translation in this body-frame direction asks, turning the
    body by turn_per_m radians per metre as it goes."""
    speeds = kinematics.wheel_speeds_from_body_twist(math.cos(direction_rad), math.sin(direction_rad), turn_per_m)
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
        result, rows = log["result"], log["rows"]
        disturbance = result["disturbance"]
        gain = DISTURBANCES[disturbance].options.get("gain", 1.0)
        path = [(float(r["true_x_m"]), float(r["true_y_m"]), float(r["true_heading_rad"])) for r in rows]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"time_bound: {args.log}: not a kiwi demo log naming its disturbance ({type(exc).__name__}: {exc})",
              file=sys.stderr)
        return 2
    robot = load_robot()
    kinematics = Kinematics(robot)
    top = gain * robot.max_wheel_speed_m_s
    accel = robot.limits.max_accel_m_s2 if args.accel is None else args.accel
    if not accel > 0:
        print(f"time_bound: --accel {args.accel} must be > 0", file=sys.stderr)
        return 2
    run, held, offset, length = [], [], [], 0.0
    offset_share = busiest_share(kinematics, math.radians(30.0))
    for (x0, y0, h0), (x1, y1, h1) in zip(path, path[1:]):
        ds = math.hypot(x1 - x0, y1 - y0)
        if ds < 1e-6:
            continue
        theta = math.atan2(y1 - y0, x1 - x0)
        turn = math.atan2(math.sin(h1 - h0), math.cos(h1 - h0)) / ds
        run.append((ds, busiest_share(kinematics, theta - h0, turn)))
        held.append((ds, busiest_share(kinematics, theta)))
        offset.append((ds, offset_share))
        length += ds
    if not run:
        print(f"time_bound: {args.log}: the run did not move", file=sys.stderr)
        return 2
    taken = result.get("time_s") or result.get("odometry_time_s")
    print(f"{args.log}: disturbance {disturbance} (motor gain {gain:g}: a wheel's top speed {top:.3f} m/s), "
          f"path {length:.2f} m, the run took {taken if taken is None else round(taken, 2)} s; "
          f"acceleration limit {accel:g} m/s^2")
    profiles = (("with the run's own headings and turns", run),
                ("with the heading held at 0 (sensor 1 along the track)", held),
                ("with the body 30 degrees off the motion (no sensor along it)", offset))
    for label, stretches in profiles:
        print(f"  least time {label}: {least_time(stretches, top, accel):.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
