"""Avoidance runs on the emulator for tests and benchmarks: seeded random worlds, and one run's outcome."""
from __future__ import annotations

import pathlib
import random
import urllib.parse

from host.eval.run_report import rows_at_rejoins, run_report

__all__ = ["CRUISE_M_S", "ROOM", "TRACK_LENGTH_M", "avoidance_run", "random_world", "rows_at_rejoins"]

TRACK_LENGTH_M = 4.0
CRUISE_M_S = 0.5  # the two-obstacle experiment's cruise speed (the demo's target figures are at it)


ROOM = "two_obstacles_lab"  # the paper's track in a walled room: random worlds with walls take its bounds


def random_world(directory: pathlib.Path, seed: int, room: bool = False) -> pathlib.Path:
    """1-3 circles of radius 0.10-0.20 m within 0.25 m of the line 0 -> 4 m, 1.1-1.8 m apart;
    room: inside the walls of the paper's track in a room (scenarios/two_obstacles_lab.toml)."""
    from host.world.load import load_world, scenario_path

    rng = random.Random(seed)
    lines = [f'name = "random{seed}"', 'description = "seeded random obstacles near the line"', "[start]",
             "x_m = 0.0", "y_m = 0.0", "heading_deg = 0.0"]
    if room:
        b = load_world(scenario_path(ROOM)).bounds
        lines += ["[bounds]", f"x_min_m = {b.x_min_m}", f"x_max_m = {b.x_max_m}", f"y_min_m = {b.y_min_m}",
                  f"y_max_m = {b.y_max_m}", "walls_at_bounds = true"]
    x = rng.uniform(1.1, 1.6)
    while x < 3.6:
        lines += ["[[circle]]", f"x_m = {x:.2f}", f"y_m = {rng.uniform(-0.25, 0.25):.2f}",
                  f"radius_m = {rng.uniform(0.10, 0.20):.2f}"]
        x += rng.uniform(1.1, 1.8)
    path = directory / f"random{seed}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def avoidance_run(world: str | pathlib.Path, seed: int, disturbed: bool, robot, cfg, controller: str = "fapc",
                  room=None, disturbance: str = "combined-40%", planner_class=None) -> dict:
    """FAPC with avoidance along the x axis from where the world starts the robot; the outcome.

    disturbed: under `disturbance` (a name of host.eval.cases.DISTURBANCES), else none.
    room: a world (host/world) whose walls the pose is localized against, None for odometry alone.
    planner_class: the AvoidancePlanner or a subclass of it (a benchmark's timed one).

    arrived: the ground truth within 3 cm of the track's end (host/eval/metrics.py), the one
    definition; ended_without_stop: the run reached its reference's end without a safe stop
    (what was counted before: under the wheel slip such a run may end 10-12 cm short);
    report: host/eval/run_report.py's account of the run.
    """
    from host.eval.cases import DISTURBANCES
    from host.planner import trajectory as tr
    from host.run import RunSpec, run

    options = {"seed": seed, **(DISTURBANCES[disturbance].options if disturbed else {})}
    accel = robot.limits.max_accel_m_s2
    outcome = run(RunSpec(robot, cfg, f"emu://{world}?{urllib.parse.urlencode(options)}",
                          reference=tr.line(TRACK_LENGTH_M, CRUISE_M_S, accel, step_m=0.1), controller=controller,
                          avoid=True, planner_speed_m_s=CRUISE_M_S, planner_accel_m_s2=accel,
                          planner_class=planner_class, room=room, room_walls_only=True))
    emu, record = outcome.emulator, outcome.record
    planner, rows = outcome.planner, record.rows
    goal = outcome.path[-1]
    rejoins = [abs(r["true_y_m"] - goal[1]) * 100 for r in rows_at_rejoins(rows, planner.events)]
    report = run_report(record, planner, emu)
    return dict(collisions=emu.collisions, clearance_cm=100 * min(r["clearance_m"] for r in rows),
                arrived=report["arrived"], ended_without_stop=record.stopped_by == "done" and not planner.stopped,
                stopped=planner.stopped, end_error_cm=report["end_error_cm"], rejoin_cm=rejoins, report=report,
                detours=sum(e.kind in ("detour", "chain") for e in planner.events),
                planner_max_us=max(record.planner_us),
                events=[e.kind for e in planner.events], record=record, planner=planner,
                # Each encoder's unbiased zero (the emulator reads floor(angle + phase)): the truth
                # the session's fit is compared with.
                encoder_zero_truth=[p - 0.5 for p in emu._encoder_phase])  # noqa: SLF001
