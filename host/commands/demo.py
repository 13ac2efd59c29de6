"""`kiwi demo`: the paper's two-obstacle experiment (Fig. 8) on the emulator with FAPC and avoidance."""
from __future__ import annotations

import json
import math
import urllib.parse
from pathlib import Path

from host.commands import CliError
from host.eval.avoidance_runs import CRUISE_M_S, rows_at_rejoins


def add_parser(subparsers):
    from host.eval.cases import DISTURBANCES

    parser = subparsers.add_parser(
        "demo", help="the paper's two-obstacle experiment on the emulator",
        description="Straight track 0 -> 4 m with two obstacles on it (scenarios/two_obstacles.toml), followed by "
                    "the FAPC with sonar avoidance on the lockstep emulator. Prints the result table, writes a PNG and "
                    "a JSON log.")
    parser.add_argument("--disturbed", action="store_true",
                        help="add the controller evaluation's combined disturbances (gain -40%%, dead zone, delay, "
                             "encoder noise, slip): the same as --disturbance combined-40%%")
    parser.add_argument("--disturbance", choices=sorted(DISTURBANCES), metavar="NAME",
                        help="one of the controller evaluation's disturbances by name (kiwi eval; e.g. "
                             "combined+40%%, the combined set with the motors 40%% strong): "
                             + ", ".join(sorted(DISTURBANCES)).replace("%", "%%"))
    parser.add_argument("--room", action="store_true",
                        help="the same track and obstacles in a walled 6.5 m x 3 m room "
                             "(scenarios/two_obstacles_lab.toml), the pose localized against its walls by the sonars "
                             "(docs/localization.md): what the wheel slip leaves of the odometry is corrected")
    parser.add_argument("--controller", default="fapc", choices=["fapc", "pid", "pdc"])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="out/demo", help="directory for demo.png and demo.json")
    parser.set_defaults(func=run)
    return parser


def run(args) -> int:
    from host.control.config import load_controller_config
    from host.eval.cases import DISTURBANCES
    from host.planner import trajectory as tr
    from host.robot import load_robot
    from host.run import RunSpec
    from host.run import run as run_control
    from host.world.load import load_world, scenario_path

    if args.disturbed and args.disturbance not in (None, "combined-40%"):
        raise CliError(f"--disturbed is --disturbance combined-40%; it cannot be combined with --disturbance "
                       f"{args.disturbance}")
    args.disturbance = "combined-40%" if args.disturbed else args.disturbance or "none"
    robot, cfg = load_robot(), load_controller_config()
    options = {"seed": args.seed, **DISTURBANCES[args.disturbance].options}
    world_name = "two_obstacles_lab" if args.room else "two_obstacles"
    world = load_world(scenario_path(world_name))
    track = world.track
    if track is None:
        raise CliError(f"the {world_name} scenario has no [track]")
    accel = robot.limits.max_accel_m_s2
    reference = tr.line(math.dist(track.from_m, track.to_m), CRUISE_M_S, accel, step_m=0.1)
    outcome = run_control(RunSpec(robot, cfg, f"emu://{world_name}?" + urllib.parse.urlencode(options),
                                  reference=reference, controller=args.controller, avoid=True,
                                  planner_speed_m_s=CRUISE_M_S, planner_accel_m_s2=accel,
                                  room=world if args.room else None, room_walls_only=True))
    record, planner, emulator = outcome.record, outcome.planner, outcome.emulator
    result = dict(disturbance=args.disturbance, **_result(record, planner, emulator, robot, track))
    if record.localizer is not None:
        result["localization"] = record.localizer.summary()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "demo.json").write_text(json.dumps(dict(result=result, rows=record.rows,
                                                   events=[e.__dict__ for e in planner.events]), default=str))
    _plot(out / "demo.png", record, planner, emulator, robot, f"{args.controller.upper()}, {_label(args)}")
    _print(result, args)
    print(f"wrote {out / 'demo.png'} and {out / 'demo.json'}")
    return 0


def _result(record, planner, emulator, robot, track) -> dict:
    rows = record.rows
    truth = [(r["true_x_m"], r["true_y_m"]) for r in rows]
    goal = track.to_m
    arrival = next((r["t_s"] for r, p in zip(rows, truth) if math.dist(p, goal) <= 0.03), None)
    # Where odometry says the robot reached the end: under wheel slip the truth may be short of it.
    believed = next((r["t_s"] for r in rows if math.dist((r["x_m"], r["y_m"]), goal) <= 0.03), None)
    path_length = sum(math.dist(a, b) for a, b in zip(truth, truth[1:]))
    # After each obstacle: the ground truth's distance from the line when the planner rejoins it
    # (the next detour may start in that same cycle).
    rejoins = [round(100 * abs(r["true_y_m"]), 2) for r in rows_at_rejoins(rows, planner.events)]
    planner_us = sorted(record.planner_us)
    return dict(time_s=arrival, arrived=arrival is not None, stopped=record.stopped_by, odometry_time_s=believed,
                end_error_cm=round(100 * math.dist(truth[-1], goal), 1),
                path_length_m=round(path_length, 3), min_clearance_cm=round(100 * min(r["clearance_m"] for r in rows), 2),
                max_deviation_cm=round(100 * max(abs(p[1]) for p in truth), 1), rejoin_error_cm=rejoins,
                collisions=emulator.collisions, planner_us_median=round(planner_us[len(planner_us) // 2], 1),
                planner_us_max=round(planner_us[-1], 1), detours=sum(e.kind == "detour" for e in planner.events))


def _label(args) -> str:
    label = {"none": "nominal", "combined-40%": "with the combined disturbances (motors 40 % weak)",
             "combined+40%": "with the combined disturbances (motors 40 % strong)"}.get(
        args.disturbance, f"with the disturbance {args.disturbance}")
    return label + (", in a walled room, localized against its walls" if args.room else "")


def _print(result: dict, args) -> None:
    print(f"the paper's two-obstacle experiment, {args.controller} with avoidance, {_label(args)}:")
    if result["time_s"]:
        arrival = f"{result['time_s']:.2f} s"
    elif result["odometry_time_s"]:
        arrival = (f"by odometry {result['odometry_time_s']:.2f} s, but the true end is "
                   f"{result['end_error_cm']:.1f} cm away (not within 3 cm)")
    else:
        arrival = f"did not arrive ({result['end_error_cm']:.1f} cm from the end)"
    rows = [("time to the end of the track", arrival),
            ("stopped", result["stopped"]), ("path length", f"{result['path_length_m']:.2f} m"),
            ("minimum surface clearance", f"{result['min_clearance_cm']:.1f} cm"),
            ("maximum deviation from the line", f"{result['max_deviation_cm']:.1f} cm"),
            ("distance from the line after each obstacle", ", ".join(f"{e} cm" for e in result["rejoin_error_cm"])),
            ("collisions", str(result["collisions"])), ("detours", str(result["detours"])),
            ("planning per control cycle", f"{result['planner_us_median']:.0f} us median, {result['planner_us_max']:.0f} us max")]
    if "localization" in result:
        loc = result["localization"]
        rows.append(("localization", f"{loc['echoes_used']} echoes used, {loc['echoes_left_out']} left out, "
                                     f"wheel creep learnt {100 * loc['creep']:.1f} %"))
    for name, value in rows:
        print(f"  {name:<44}{value}")


def _plot(path, record, planner, emulator, robot, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    from host.plot import draw_world

    fig, ax = plt.subplots(figsize=(10, 4), dpi=110)
    draw_world(ax, emulator.world)
    xs, ys = zip(*record.path)
    ax.plot(xs, ys, "k--", lw=1, label="track")
    for o in planner.obstacles:
        ax.add_patch(Circle((o.x_m, o.y_m), o.radius_m, fill=False, color="tab:red", ls=":", label=None))
    if planner.hits:
        hx, hy = zip(*planner.hits)
        ax.scatter(hx, hy, s=4, color="tab:red", label="sonar echoes")
    ax.plot([r["ref_x_m"] for r in record.rows], [r["ref_y_m"] for r in record.rows], color="tab:blue", lw=1,
            label="reference (with detours)")
    ax.plot([r["true_x_m"] for r in record.rows], [r["true_y_m"] for r in record.rows], color="tab:green", lw=2,
            label="actual path")
    ax.set_aspect("equal", adjustable="datalim")
    bounds = emulator.world.bounds
    if bounds is None or not bounds.walls_at_bounds:
        ax.set_xlim(-0.5, 4.6)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"two obstacles on a straight track (paper Fig. 8), elliptical detours:\n{label}", fontsize=10)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
