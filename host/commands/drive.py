"""`kiwi drive`: open-loop driving through the kinematics, one twist or a list of legs, with log and plot."""
from __future__ import annotations

import math

from host.commands import CliError
from host.commands.common import Progress, add_port_options, finite, open_link, output_file
from host.kinematics import Kinematics, Odometry
from host.link import LinkError
from host.robot import load_robot
from host.runlog import RunLog

MAX_TWIST = 5.0  # m/s or rad/s: beyond it a value is a typo, not a command


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "drive", help="drive open loop: a body twist for some seconds, or a list of legs",
        description="Send the servo targets of a twist (through the inverse kinematics, no feedback) once per "
                    "telemetry sample, then stop. Prints the odometry, and with the emulator the ground truth.")
    add_port_options(parser)
    parser.add_argument("--vx", type=float, default=0.0, help="body-frame x velocity, m/s")
    parser.add_argument("--vy", type=float, default=0.0, help="body-frame y velocity, m/s")
    parser.add_argument("--wz", type=float, default=0.0, help="yaw rate, rad/s")
    parser.add_argument("--for", dest="duration", type=float, default=None, metavar="SECONDS",
                        help="how long to apply the twist")
    parser.add_argument("--legs", default=None, metavar="VX,VY,WZ,S;...",
                        help="several twists in turn, e.g. '0.3,0,0,2;0,0.3,0,2' (instead of --vx ... --for)")
    parser.add_argument("--log", default=None, metavar="FILE", help="write a .jsonl or .csv log of every sample")
    parser.add_argument("--plot", default=None, metavar="FILE.png", help="plot the commanded and actual path")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.set_defaults(func=run)
    return parser


def parse_legs(args) -> list[tuple[float, float, float, float]]:
    if args.legs is not None:
        legs = []
        for i, text in enumerate(filter(None, (p.strip() for p in args.legs.split(";"))), 1):
            try:
                values = [float(v) for v in text.split(",")]
            except ValueError:
                raise CliError(f"--legs: leg {i} {text!r} is not four numbers VX,VY,WZ,SECONDS") from None
            if len(values) != 4:
                raise CliError(f"--legs: leg {i} {text!r} is not four numbers VX,VY,WZ,SECONDS")
            legs.append(tuple(values))
        if not legs:
            raise CliError("--legs is empty")
    else:
        if args.duration is None:
            raise CliError("give --for SECONDS (or --legs)")
        legs = [(args.vx, args.vy, args.wz, args.duration)]
    for i, (vx, vy, wz, seconds) in enumerate(legs, 1):
        for name, value in (("vx", vx), ("vy", vy), ("wz", wz)):
            finite(f"leg {i} {name}", value, -MAX_TWIST, MAX_TWIST)
        finite(f"leg {i} duration", seconds, 0.0, 3600.0, "s")
    return legs


def run(args) -> int:
    legs = parse_legs(args)
    robot = load_robot(args.robot)
    kin = Kinematics(robot)
    try:
        log = RunLog(args.log)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.plot:
        output_file("--plot", args.plot, ".png")
    link = open_link(args, robot)
    emulator = getattr(link.port, "emulator", None)
    start = emulator.plant.pose if emulator else (0.0, 0.0, 0.0)
    try:
        result = _drive(link, kin, robot, legs, log, start, emulator)
    finally:
        _stop(link)
        log.close()
        link.close()
    result["link"] = link.summary()
    if args.plot:
        from host.plot import plot_paths

        try:
            plot_paths(args.plot, result.pop("paths"), "kiwi drive (open loop)",
                       emulator.world if emulator else None, robot.body.radius_m)
        except ValueError as exc:
            raise CliError(str(exc)) from None
    else:
        result.pop("paths")
    _report(result, args.json)
    return 0


def _stop(link) -> None:
    """Stops the motors whatever happened; the MCU's own timeout is the backstop."""
    try:
        link.stop()
        link.next_sample(0.1)
    except (LinkError, OSError):
        pass


def _drive(link, kin, robot, legs, log, start, emulator) -> dict:
    odometry = Odometry(robot, pose=start)
    total = sum(leg[3] for leg in legs)
    progress = Progress(total, "drive")
    cmd = list(start)
    paths = {"commanded": [start[:2]], "odometry": [start[:2]], "ground truth": [start[:2]] if emulator else []}
    saturated = 0
    first = link.next_sample(1.0)
    if first is None:
        raise LinkError(f"no telemetry from {link.name}")
    odometry.reset(start, first.counts)
    t0 = last_t = first.t_mcu_s
    leg_index, leg_end = 0, legs[0][3]
    while True:
        sample = link.latest_sample(0.5)
        if sample is None:
            raise LinkError(f"telemetry from {link.name} stopped")
        elapsed, dt = sample.t_mcu_s - t0, sample.t_mcu_s - last_t
        last_t = sample.t_mcu_s
        vx, vy, wz, _ = legs[leg_index]
        c, s = math.cos(cmd[2]), math.sin(cmd[2])
        cmd = [cmd[0] + (c * vx - s * vy) * dt, cmd[1] + (s * vx + c * vy) * dt, cmd[2] + wz * dt]
        pose = odometry.update(sample.counts, sample.t_mcu_s)
        while leg_index < len(legs) and elapsed >= leg_end:
            leg_index += 1
            leg_end += legs[leg_index][3] if leg_index < len(legs) else 0.0
        if leg_index >= len(legs):
            break
        vx, vy, wz, _ = legs[leg_index]
        speeds, factor = kin.saturate(kin.wheel_speeds_from_body_twist(vx, vy, wz))
        saturated += factor < 1.0
        targets = kin.targets_from_wheel_speeds(speeds)
        link.send_targets(targets)
        row = dict(t_s=elapsed, leg=leg_index + 1, target1=targets[0], target2=targets[1], target3=targets[2],
                   odom_x_m=pose.x_m, odom_y_m=pose.y_m, odom_heading_rad=pose.heading_rad,
                   cmd_x_m=cmd[0], cmd_y_m=cmd[1], cmd_heading_rad=cmd[2],
                   sonar_sensor=sample.sonar_sensor, sonar_m=sample.sonar_m)
        paths["commanded"].append((cmd[0], cmd[1]))
        paths["odometry"].append((pose.x_m, pose.y_m))
        if emulator:
            tx, ty, tphi = emulator.plant.pose
            row.update(true_x_m=tx, true_y_m=ty, true_heading_rad=tphi)
            paths["ground truth"].append((tx, ty))
        log.write(row)
        progress.update(elapsed, f"leg {leg_index + 1}/{len(legs)}")
    progress.close()
    result = dict(duration_s=round(last_t - t0, 3), samples_saturated=saturated, commanded=_pose(cmd),
                  odometry=_pose(odometry.pose), paths=paths)
    if emulator:
        truth = emulator.plant.pose
        result.update(ground_truth=_pose(truth), collisions=emulator.collisions,
                      error_truth_vs_commanded_m=round(math.dist(truth[:2], cmd[:2]), 4),
                      error_odometry_vs_truth_m=round(math.dist(truth[:2], odometry.pose[:2]), 4))
    else:
        result["error_odometry_vs_commanded_m"] = round(math.dist(odometry.pose[:2], cmd[:2]), 4)
    return result


def _pose(p) -> dict:
    return dict(x_m=round(p[0], 4), y_m=round(p[1], 4), heading_deg=round(math.degrees(p[2]), 2))


def _report(result: dict, as_json: bool) -> None:
    import json

    if as_json:
        print(json.dumps(result))
        return
    print(f"drove {result['duration_s']} s open loop ({result['samples_saturated']} samples saturated)")
    for key in ("commanded", "odometry", "ground_truth"):
        if key in result:
            p = result[key]
            print(f"  {key.replace('_', ' '):<12} x {p['x_m']:+.4f} m  y {p['y_m']:+.4f} m  heading {p['heading_deg']:+.2f} deg")
    for key in ("error_truth_vs_commanded_m", "error_odometry_vs_truth_m", "error_odometry_vs_commanded_m"):
        if key in result:
            print(f"  {key.replace('_', ' ')}: {result[key]} m")
    if "collisions" in result:
        print(f"  collisions: {result['collisions']}")
    print("  link: " + ", ".join(f"{k} {v}" for k, v in result["link"].items()))
