"""`kiwi wheels`: wheel speeds, wheel rpm and servo targets for a commanded twist."""
from __future__ import annotations

import argparse
import json
import math

from host.commands import CliError
from host.kinematics import Kinematics
from host.robot import Robot, load_robot

WHEEL_NAMES = ("M1", "M2", "M3")
# Far beyond any robot of this class; a larger value is a typo (e.g. mm/s for m/s).
ABSURD_SPEED_M_S = 100.0
ABSURD_YAW_RATE_RAD_S = 100.0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the `wheels` subcommand."""
    parser = subparsers.add_parser(
        "wheels",
        help="wheel speeds, rpm and servo targets for a twist",
        description="Print each wheel's speed, rpm and servo target for a twist. The twist is in the "
                    "robot (body) frame unless --heading is given; then --vx and --vy are world-frame "
                    "velocities and --heading is the robot's heading. All wheels are scaled by one "
                    "factor when one would exceed the no-load speed, so the direction of motion is kept.",
    )
    parser.add_argument("--vx", type=float, default=0.0, metavar="VX",
                        help="velocity along x, m/s (robot x axis; world x with --heading; default 0)")
    parser.add_argument("--vy", type=float, default=0.0, metavar="VY",
                        help="velocity along y, m/s (robot y axis; world y with --heading; default 0)")
    parser.add_argument("--wz", type=float, default=0.0, metavar="WZ",
                        help="yaw rate, rad/s, counter-clockwise positive (default 0)")
    parser.add_argument("--heading", type=float, default=None, metavar="PHI",
                        help="robot heading, degrees; makes --vx and --vy world-frame")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    parser.add_argument("--robot", default=None, metavar="FILE",
                        help="robot description (default: the repository's config/robot.toml)")
    parser.set_defaults(func=run)
    return parser


def _checked(option: str, value, limit: float, unit: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise CliError(f"{option} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise CliError(f"{option} must be a finite number, got {value}")
    if abs(number) > limit:
        raise CliError(f"{option} {number:g} {unit} is absurd (more than {limit:g} {unit} in magnitude)")
    return number


def _clean(value: float) -> float:
    """Rounding noise such as -1.8e-16 shown as 0."""
    return round(float(value), 9) + 0.0


def wheel_report(robot: Robot, vx_m_s: float, vy_m_s: float, wz_rad_s: float,
                 heading_deg: float | None = None) -> dict:
    """The numbers `kiwi wheels` prints, as a JSON-ready dict."""
    kinematics = Kinematics(robot)
    if heading_deg is None:
        requested = kinematics.wheel_speeds_from_body_twist(vx_m_s, vy_m_s, wz_rad_s)
    else:
        requested = kinematics.wheel_speeds_from_world_twist(vx_m_s, vy_m_s, wz_rad_s, math.radians(heading_deg))
    body_twist = kinematics.body_twist_from_wheel_speeds(requested)
    speeds, factor = kinematics.saturate(requested)
    targets = kinematics.targets_from_wheel_speeds(speeds)
    rpm_per_m_s = 60.0 / robot.wheels.circumference_m
    return {
        "frame": "body" if heading_deg is None else "world",
        "heading_deg": heading_deg,
        "twist": {"vx_m_s": vx_m_s, "vy_m_s": vy_m_s, "wz_rad_s": wz_rad_s},
        "body_twist": {"vx_m_s": _clean(body_twist[0]), "vy_m_s": _clean(body_twist[1]),
                       "wz_rad_s": _clean(body_twist[2])},
        "max_wheel_speed_m_s": robot.max_wheel_speed_m_s,
        "saturated": factor < 1.0,
        "scale_factor": factor,
        "neutral_target": robot.servo.neutral,
        "dead_zone_steps": robot.motor.dead_zone_steps,
        "wheels": [
            {
                "name": name,
                "angle_deg": angle,
                "requested_speed_m_s": _clean(wanted),
                "speed_m_s": _clean(speed),
                "rpm": _clean(speed * rpm_per_m_s),
                "target": target,
            }
            for name, angle, wanted, speed, target in zip(WHEEL_NAMES, robot.wheels.angles_deg, requested,
                                                         speeds, targets)
        ],
    }


def _table(report: dict, robot_name: str) -> str:
    twist = report["twist"]
    if report["frame"] == "body":
        lines = [f"twist (body frame): vx = {twist['vx_m_s']:.3f} m/s, vy = {twist['vy_m_s']:.3f} m/s, "
                 f"wz = {twist['wz_rad_s']:.3f} rad/s"]
    else:
        body = report["body_twist"]
        lines = [f"twist (world frame, heading {report['heading_deg']:g} deg): xdot = {twist['vx_m_s']:.3f} m/s, "
                 f"ydot = {twist['vy_m_s']:.3f} m/s, phidot = {twist['wz_rad_s']:.3f} rad/s",
                 f"  in the body frame: vx = {body['vx_m_s']:.3f} m/s, vy = {body['vy_m_s']:.3f} m/s, "
                 f"wz = {body['wz_rad_s']:.3f} rad/s"]
    lines.append(f"robot: {robot_name}")
    lines.append(f"{'wheel':<6}{'angle_deg':>10}{'speed_m_s':>11}{'rpm':>9}{'target':>8}")
    for wheel in report["wheels"]:
        lines.append(f"{wheel['name']:<6}{wheel['angle_deg']:>10.1f}{wheel['speed_m_s']:>11.3f}"
                     f"{wheel['rpm']:>9.2f}{wheel['target']:>8d}")
    peak = max(abs(w["requested_speed_m_s"]) for w in report["wheels"])
    limit = report["max_wheel_speed_m_s"]
    if report["saturated"]:
        lines.append(f"saturation: all wheels scaled by {report['scale_factor']:.3f} "
                     f"(peak {peak:.3f} m/s > no-load {limit:.3f} m/s)")
    else:
        lines.append(f"saturation: none (peak {peak:.3f} m/s, no-load {limit:.3f} m/s)")
    lines.append(f"servo targets: {report['neutral_target']} stop, dead zone of {report['dead_zone_steps']} steps compensated")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Print the wheel speeds for args.vx, args.vy, args.wz (and args.heading); 0 on success."""
    vx = _checked("--vx", args.vx, ABSURD_SPEED_M_S, "m/s")
    vy = _checked("--vy", args.vy, ABSURD_SPEED_M_S, "m/s")
    wz = _checked("--wz", args.wz, ABSURD_YAW_RATE_RAD_S, "rad/s")
    heading = getattr(args, "heading", None)
    if heading is not None:
        heading = _checked("--heading", heading, math.inf, "deg")
    robot_path = getattr(args, "robot", None)
    robot = load_robot(robot_path)
    report = wheel_report(robot, vx, vy, wz, heading)
    if getattr(args, "json", False):
        print(json.dumps(report, indent=2))
    else:
        print(_table(report, robot_path if robot_path is not None else "config/robot.toml"))
    return 0
