"""`kiwi demo`: a run on the emulator with FAPC and avoidance, the paper's two-obstacle experiment (Fig. 8) by default."""
from __future__ import annotations

import json
import math
import urllib.parse

from host.commands import CliError
from host.commands.common import finite, load_world_option, output_folder
from host.commands.outcome import finish
from host.eval.avoidance_runs import CRUISE_M_S
from host.eval.run_report import rows_at_rejoins

PAPER_WORLD, PAPER_ROOM = "two_obstacles", "two_obstacles_lab"


def add_parser(subparsers):
    from host.eval.cases import DISTURBANCES

    parser = subparsers.add_parser(
        "demo", help="the paper's two-obstacle experiment (or any world and trajectory) on the emulator",
        description="A run of the FAPC with sonar avoidance on the lockstep emulator, by default the paper's "
                    "experiment: straight track 0 -> 4 m with two obstacles on it (scenarios/two_obstacles.toml). "
                    "--world and --trajectory make it any world and any trajectory. Prints the result table, writes "
                    "a PNG and a JSON log.")
    parser.add_argument("--world", default=None, metavar="NAME|FILE",
                        help="the emulator's world, a scenario name or a file (default two_obstacles, or "
                             "two_obstacles_lab with --room)")
    parser.add_argument("--trajectory", default=None, metavar="FILE|line|ellipse|figure8",
                        help="a built-in name or a CSV/JSON file of drawn points, placed where the world starts the "
                             "robot (default: the world's [track], a straight line)")
    parser.add_argument("--speed", type=float, default=CRUISE_M_S, metavar="M_S",
                        help=f"cruise speed (default {CRUISE_M_S}, the paper's experiment's)")
    parser.add_argument("--disturbed", action="store_true",
                        help="add the controller evaluation's combined disturbances (gain -40%%, dead zone, delay, "
                             "encoder noise, slip): the same as --disturbance combined-40%%")
    parser.add_argument("--disturbance", choices=sorted(DISTURBANCES), metavar="NAME",
                        help="one of the controller evaluation's disturbances by name (kiwi eval; e.g. "
                             "combined+40%%, the combined set with the motors 40%% strong): "
                             + ", ".join(sorted(DISTURBANCES)).replace("%", "%%"))
    parser.add_argument("--room", action="store_true",
                        help="localize the pose against the world's walls by the sonars (docs/localization.md): "
                             "what the wheel slip leaves of the odometry is corrected; without --world, the same "
                             "track and obstacles in a walled 6.5 m x 3 m room (scenarios/two_obstacles_lab.toml)")
    parser.add_argument("--controller", default="fapc", choices=["fapc", "pid", "pdc", "mpc", "mrac"])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="out/demo", help="directory for demo.png and demo.json")
    parser.set_defaults(func=run)
    return parser


def run(args) -> int:
    from host.control.config import load_controller_config
    from host.eval.cases import DISTURBANCES
    from host.planner import trajectory as tr
    from host.robot import load_robot
    from host.run import RunError, RunSpec
    from host.run import run as run_control
    from host.run.spec import MIN_SPEED_M_S

    if args.disturbed and args.disturbance not in (None, "combined-40%"):
        raise CliError(f"--disturbed is --disturbance combined-40%; it cannot be combined with --disturbance "
                       f"{args.disturbance}")
    args.disturbance = "combined-40%" if args.disturbed else args.disturbance or "none"
    robot, cfg = load_robot(), load_controller_config()
    speed = finite("--speed", args.speed, MIN_SPEED_M_S, robot.limits.max_speed_m_s, "m/s")
    world_name = args.world or (PAPER_ROOM if args.room else PAPER_WORLD)
    world = load_world_option("--world", world_name)
    if args.room and not world.segments:
        raise CliError(f"--room: {world.source} has no walls to localize against")
    out = output_folder("--out", args.out)
    options = {"seed": args.seed, **DISTURBANCES[args.disturbance].options}
    accel = robot.limits.max_accel_m_s2
    if args.trajectory is None:
        if world.track is None:
            raise CliError(f"--world {world_name}: {world.source} has no [track]; give --trajectory")
        # The paper's track: a straight line at the experiment's acceleration, the planner at its speed.
        reference = tr.line(world.track.length_m, speed, accel, step_m=0.1)
        planner = dict(planner_speed_m_s=speed, planner_accel_m_s2=accel)
    else:
        reference, planner = args.trajectory, {}
    try:
        outcome = run_control(RunSpec(robot, cfg, f"emu://{world_name}?" + urllib.parse.urlencode(options),
                                      reference=reference, speed_m_s=speed, controller=args.controller, avoid=True,
                                      room=world if args.room else None, room_walls_only=True, **planner))
    except RunError as exc:
        raise CliError(str(exc)) from None
    from host.eval.run_report import run_report

    record, planner, emulator = outcome.record, outcome.planner, outcome.emulator
    report = run_report(record, planner, emulator)
    name = outcome.reference.name
    result = dict(disturbance=args.disturbance, **_result(record, planner, emulator), world=world.name,
                  trajectory=name, report=report)
    if record.localizer is not None:
        result["localization"] = record.localizer.summary()
    (out / "demo.json").write_text(json.dumps(dict(result=result, rows=record.rows,
                                                   events=[e.__dict__ for e in planner.events]), default=str))
    from host.plot import plot_run

    paper = args.world is None and args.trajectory is None
    title = ("two obstacles on a straight track (paper Fig. 8), elliptical detours" if paper
             else f"{name} in {world.name}, with sonar avoidance")
    plot_run(out / "demo.png", record, planner, emulator.world, robot.body.radius_m,
             f"{title}:\n{args.controller.upper()}, {_label(args)}")
    _print(result, args, "the paper's two-obstacle experiment" if paper else f"{name} in {world.name}")
    print(f"wrote {out / 'demo.png'} and {out / 'demo.json'}")
    return finish("demo", report, False)


def _result(record, planner, emulator) -> dict:
    """The demo's figures (the paper's table); the arrival is metrics.py's, by the ground truth and,
    apart, by odometry (under wheel slip the truth may be short of where odometry ends)."""
    from host.eval.metrics import arrival_s, track_progress

    rows, path = record.rows, record.path
    times = [r["t_s"] for r in rows]
    truth = [(r["true_x_m"], r["true_y_m"]) for r in rows]
    believed = [(r["x_m"], r["y_m"]) for r in rows]
    along, off = track_progress(path, truth)
    arrival = arrival_s(times, truth, along, path)
    believed_arrival = arrival_s(times, believed, track_progress(path, believed)[0], path)
    path_length = sum(math.dist(a, b) for a, b in zip(truth, truth[1:]))
    # After each obstacle: the ground truth's distance from the track when the planner rejoins it
    # (the next detour may start in that same cycle).
    index = {id(r): i for i, r in enumerate(rows)}
    rejoins = [round(100 * off[index[id(r)]], 2) for r in rows_at_rejoins(rows, planner.events)]
    planner_us = sorted(record.planner_us)
    return dict(time_s=arrival, arrived=arrival is not None, stopped=record.stopped_by,
                odometry_time_s=believed_arrival, end_error_cm=round(100 * math.dist(truth[-1], path[-1]), 1),
                path_length_m=round(path_length, 3), min_clearance_cm=round(100 * min(r["clearance_m"] for r in rows), 2),
                max_deviation_cm=round(100 * max(off), 1), rejoin_error_cm=rejoins,
                collisions=emulator.collisions, planner_us_median=round(planner_us[len(planner_us) // 2], 1),
                planner_us_max=round(planner_us[-1], 1), detours=sum(e.kind == "detour" for e in planner.events))


def _label(args) -> str:
    label = {"none": "nominal", "combined-40%": "with the combined disturbances (motors 40 % weak)",
             "combined+40%": "with the combined disturbances (motors 40 % strong)"}.get(
        args.disturbance, f"with the disturbance {args.disturbance}")
    return label + (", in a walled room, localized against its walls" if args.room else "")


def _print(result: dict, args, what: str) -> None:
    print(f"{what}, {args.controller} with avoidance, {_label(args)}:")
    if result["time_s"]:
        arrival = f"{result['time_s']:.2f} s"
    elif result["odometry_time_s"]:
        arrival = (f"by odometry {result['odometry_time_s']:.2f} s, but the true end is "
                   f"{result['end_error_cm']:.1f} cm away (not within 3 cm)")
    else:
        arrival = f"did not arrive ({result['end_error_cm']:.1f} cm from the end)"
    report = result["report"]
    followed = report["followed_within_2cm_fraction"]
    rows = [("time to the end of the track", arrival),
            ("stopped", result["stopped"]), ("path length", f"{result['path_length_m']:.2f} m"),
            ("minimum surface clearance", f"{result['min_clearance_cm']:.1f} cm"),
            ("maximum deviation from the track", f"{result['max_deviation_cm']:.1f} cm"),
            ("distance from the track after each obstacle", ", ".join(f"{e} cm" for e in result["rejoin_error_cm"])),
            ("within 2 cm of the track outside the detours",
             f"{100 * followed:.1f} % of the samples" if followed is not None else "-"),
            ("collisions", str(result["collisions"])), ("detours", str(result["detours"])),
            ("planning per control cycle", f"{result['planner_us_median']:.0f} us median, {result['planner_us_max']:.0f} us max")]
    if "localization" in result:
        loc = result["localization"]
        rows.append(("localization", f"{loc['echoes_used']} echoes used, {loc['echoes_left_out']} left out, "
                                     f"wheel creep learnt {100 * loc['creep']:.1f} %"))
    for name, value in rows:
        print(f"  {name:<46}{value}")
