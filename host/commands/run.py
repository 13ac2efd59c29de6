"""`kiwi run`: follow a trajectory with a controller on the emulator or a real robot; log, plot, safe stop."""
from __future__ import annotations

import json
import os
import sys
import urllib.parse

from host.commands import CliError
from host.commands.common import (Progress, add_port_options, check_link_options, finite, load_world_option,
                                  output_file)
from host.commands.outcome import finish, report_lines, warn_blocked
from host.control.controllers import CONTROLLER_NAMES
from host.run.spec import CLOUD_WAIT_RANGE_S, MIN_SPEED_M_S, within


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "run", help="follow a trajectory with a controller",
        description="Follow a trajectory (line, ellipse, figure8, or a drawn trajectory file) with a controller over "
                    "--port. The trajectory starts where the robot stands. Ctrl-C or any error stops the motors.")
    add_port_options(parser)
    parser.add_argument("--trajectory", default=None, metavar="FILE|line|ellipse|figure8",
                        help="a built-in name or a CSV/JSON file of drawn points (default line; with --cloud "
                             "and --route roadmap: route to its end instead of the map's goal)")
    parser.add_argument("--controller", default="fapc", choices=CONTROLLER_NAMES)
    parser.add_argument("--speed", type=float, default=None, metavar="M_S", help="cruise speed (default 0.3)")
    parser.add_argument("--controller-config", default=None, metavar="FILE", help="default config/controller.toml")
    parser.add_argument("--log", default=None, metavar="FILE", help="write a .jsonl or .csv log of every sample")
    parser.add_argument("--plot", default=None, metavar="FILE.png", help="plot reference, odometry (and the localized pose) and truth")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--no-avoid", action="store_true",
                        help="follow the track without sonar avoidance (by default the robot avoids whenever it "
                             "has sonars, on every trajectory)")
    parser.add_argument("--room", default=None, metavar="WORLD",
                        help="a world file or scenario name of the room the robot is in: the pose is odometry "
                             "corrected by sonar echoes off its walls and fixtures (docs/localization.md); without "
                             "an emulator the robot must stand at the world's start pose")
    cloud = parser.add_argument_group("cloud (docs/cloud.md)")
    cloud.add_argument("--cloud", default=None, metavar="URL",
                       help="use the cloud service at URL: route on its roadmap, PDC gains, adaptation")
    cloud.add_argument("--map", default=None, metavar="ID[=WORLD]",
                       help="the service's map to route on; uploaded from WORLD if the service lacks it "
                            "(default: an emu:// port's world, uploaded if missing)")
    cloud.add_argument("--adapt", default="robot", choices=["robot", "cloud"],
                       help="where the FAPC's adaptive law runs (default robot; cloud: slow estimates from "
                            "streamed telemetry, blended in)")
    cloud.add_argument("--route", default="roadmap", choices=["roadmap", "trajectory"],
                       help="roadmap (default): plan from the robot to the map's goal on the cloud's roadmap and "
                            "follow it with sonar avoidance; trajectory: follow --trajectory as without --cloud")
    cloud.add_argument("--cloud-token", default=None, help="bearer token (default: $KIWI_CLOUD_TOKEN)")
    cloud.add_argument("--cloud-wait-s", type=float, default=10.0, metavar="S",
                       help="longest wait for the map, the first plan and the gains before the motors start "
                            "(default 10)")
    cloud.add_argument("--cloud-fallback", action="store_true",
                       help="with the roadmap route: if the service does not answer or finds no route within "
                            "--cloud-wait-s, drive the straight line to the goal with sonar avoidance (and say so "
                            "on the last line); without it such a run is refused before the motors start")
    cloud.add_argument("--no-pace", action="store_true",
                       help="with an emu:// port, run the lockstep emulator as fast as it goes instead of at the "
                            "wall clock's pace")
    parser.set_defaults(func=run)
    return parser


def run(args) -> int:
    from host.control.config import load_controller_config
    from host.eval.metrics import summarize
    from host.eval.run_report import run_report
    from host.robot import load_robot
    from host.run import CloudOptions, RunError, RunSpec
    from host.run import run as run_control
    from host.runlog import RunLog

    robot = load_robot(args.robot)
    cfg = load_controller_config(args.controller_config)
    speed = 0.3 if args.speed is None else args.speed
    if not within(speed, (MIN_SPEED_M_S, robot.limits.max_speed_m_s)):
        raise CliError(f"--speed {speed:g} m/s must be within {MIN_SPEED_M_S:g}-{robot.limits.max_speed_m_s:g} m/s "
                       "(limits.max_speed_m_s)")
    if args.plot:
        output_file("--plot", args.plot, ".png")
    cloud = None
    if args.cloud_fallback and not args.cloud:
        raise CliError("--cloud-fallback needs --cloud URL")
    if args.cloud:
        from host.cloud.robot.transport import service_url_problem

        problem = service_url_problem(args.cloud)
        if problem is not None:
            raise CliError(f"--cloud {args.cloud}: {problem}")
        finite("--cloud-wait-s", args.cloud_wait_s, *CLOUD_WAIT_RANGE_S, "s")
        if args.adapt == "cloud" and args.controller != "fapc":
            raise CliError("--adapt cloud needs --controller fapc (the cloud estimates the FAPC's rule models)")
        token = args.cloud_token if args.cloud_token is not None else os.environ.get("KIWI_CLOUD_TOKEN") or None
        cloud = CloudOptions(args.cloud, map=args.map, adapt=args.adapt, route=args.route, token=token,
                             wait_s=args.cloud_wait_s, pace=not args.no_pace, fallback=args.cloud_fallback,
                             route_to=args.trajectory if args.route == "roadmap" else None)
    room = _room(args.room)
    check_link_options(args, robot)
    if args.no_avoid and cloud is not None and args.route == "roadmap":
        raise CliError("--no-avoid: the cloud's roadmap route always avoids with the sonars; use --route trajectory")
    known = _known_map_track(args, robot, speed, room) if cloud is None or args.route == "trajectory" else None
    try:
        log = RunLog(args.log)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    avoid = False if args.no_avoid else None
    if args.no_avoid:
        print("kiwi run: avoidance off (--no-avoid): the robot will not leave the track for an obstacle",
              file=sys.stderr)
    if known is not None:
        warn_blocked("run", *known, robot.body.radius_m, known[0].name, not args.no_avoid)
    progress = Progress(0.0, f"run {args.controller}" + (" (cloud)" if cloud else ""))
    spec = RunSpec(robot, cfg, args.port, reference=args.trajectory or "line", speed_m_s=speed,
                   controller=args.controller, baud=args.baud, timeout_s=args.timeout, room=room, cloud=cloud,
                   avoid=avoid, log=log, on_progress=lambda t, end: progress.update(t, total_s=end))
    try:
        outcome = run_control(spec)
    except RunError as exc:
        raise CliError(str(exc)) from None
    finally:
        progress.close()
        log.close()
    record, reference, emulator = outcome.record, outcome.reference, outcome.emulator
    result = summarize(record, reference.duration_s)
    report = run_report(record, outcome.planner, emulator)
    # The one arrival (host/eval/metrics.py): wherever the reference's clock was when it happened.
    result.update(report, controller=args.controller, trajectory=reference.name, link=outcome.link_summary,
                  time_s=report["arrival_s"] if report["arrived"] else record.duration_s,
                  final_error_cm=report["end_error_cm"])
    if cloud is not None:
        result["cloud"] = outcome.cloud
    if record.localizer is not None:
        result["localization"] = dict(room=room.source, **record.localizer.summary())
    if args.plot:
        from host.plot import plot_run

        try:
            plot_run(args.plot, record, outcome.planner, emulator.world if emulator else None, robot.body.radius_m,
                     f"kiwi run: {args.controller} on {reference.name}"
                     + ("" if outcome.planner is not None else ", without avoidance"))
        except ValueError as exc:
            raise CliError(str(exc)) from None
    if args.json:
        print(json.dumps(result, default=str))
    else:
        _print(args, result, reference)
        if cloud is not None:
            loop = outcome.cloud["loop"]
            print(f"  cloud: {outcome.cloud.get('route_source', 'trajectory')}; controller step "
                  f"{loop['controller_step_us']['p99']} us p99; loop period {loop['period_ms']['median']} / "
                  f"{loop['period_ms']['p99']} / {loop['period_ms']['max']} ms (median / p99 / max), "
                  f"{loop['skipped_samples']} samples skipped; stopped: {record.stopped_by}")
    if cloud is not None and outcome.cloud.get("fallback"):
        # The run drove what was asked only in part: said last, where a user looks (stderr under --json).
        sys.stdout.flush()
        print(f"kiwi run: {outcome.cloud['fallback']}: drove the straight line to the goal with avoidance "
              "(--cloud-fallback), not a cloud route", file=sys.stderr if args.json else sys.stdout)
    return finish("run", report, args.json)


def _known_map_track(args, robot, speed, room):
    """(the known map, the track placed where the robot will start) with --room or an emu:// port's
    world, else None; the trajectory is loaded here, so that a bad file is named before the run."""
    from host.control.session import placed
    from host.planner.references import as_trajectory

    world = None
    if args.port.startswith("emu://"):
        from host.world.load import WorldError, load_world, scenario_path

        name = urllib.parse.urlsplit(args.port)
        name = (name.netloc + name.path).rstrip("/") or "empty"
        try:
            world = load_world(scenario_path(name))
        except (WorldError, OSError):
            world = None  # the link names a bad world when it opens
    start = world if world is not None else room
    trajectory = as_trajectory(args.trajectory or "line", speed, robot, start)
    known = room if room is not None else world
    if known is None:
        return None
    origin = (start.start.x_m, start.start.y_m, start.start.heading_rad)
    return known, placed(trajectory, origin)[1]


def _room(name):
    """The --room world, checked before the link opens; None without one."""
    if name is None:
        return None
    room = load_world_option("--room", name)
    if not room.segments and not room.circles:
        raise CliError(f"--room {name}: {room.source} has no walls or fixtures to range against")
    return room


def _print(args, result, reference) -> None:
    print(f"{args.controller} on {reference.name} ({reference.length_m:.2f} m, {reference.duration_s:.1f} s): "
          f"RMS cross-track {result['rms_xtrack_cm']:.2f} cm, max {result['max_xtrack_cm']:.2f} cm, final error "
          f"{result['final_error_cm']:.2f} cm ({result['source']}); controller step {result['step_us_median']:.0f} us "
          f"median; {result['saturated']} saturated samples")
    print("  link: " + ", ".join(f"{k} {v}" for k, v in result["link"].items()))
    if "localization" in result:
        print("  localization: " + ", ".join(f"{k} {v}" for k, v in result["localization"].items()))
    for line in report_lines(result):
        print(line)
