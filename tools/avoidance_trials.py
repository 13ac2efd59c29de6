"""Avoidance on seeded random obstacle placements near a straight track: prints each trial's outcome.

Usage: python tools/avoidance_trials.py [--trials 12] [--disturbed]
Each trial: 1-3 circles of radius 0.10-0.20 m within 0.25 m of the line 0 -> 4 m; FAPC with
avoidance at 0.5 m/s. Reports collisions, minimum clearance, arrival or the stop's reason.
"""
import argparse
import math
import pathlib
import random
import sys
import tempfile
import urllib.parse
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

import sim_device  # noqa: E402
from host.control.config import load_controller_config  # noqa: E402
from host.control.session import ControlSession  # noqa: E402
from host.eval.cases import DISTURBANCES, make_controller  # noqa: E402
from host.link import Link  # noqa: E402
from host.planner import trajectory as tr  # noqa: E402
from host.planner.avoidance import AvoidancePlanner  # noqa: E402
from host.robot import load_robot  # noqa: E402


def random_world(directory: pathlib.Path, seed: int) -> pathlib.Path:
    rng = random.Random(seed)
    lines = [f'name = "random{seed}"', 'description = "seeded random obstacles near the line"', "[start]",
             "x_m = 0.0", "y_m = 0.0", "heading_deg = 0.0"]
    x = rng.uniform(1.1, 1.6)
    while x < 3.6:
        lines += ["[[circle]]", f"x_m = {x:.2f}", f"y_m = {rng.uniform(-0.25, 0.25):.2f}",
                  f"radius_m = {rng.uniform(0.10, 0.20):.2f}"]
        x += rng.uniform(1.1, 1.8)
    path = directory / f"random{seed}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def trial(world: pathlib.Path, seed: int, disturbed: bool, robot, cfg):
    options = {"seed": seed, **(DISTURBANCES["combined-40%"].options if disturbed else {})}
    link = Link.open(f"emu://{world}?{urllib.parse.urlencode(options)}")
    link.connect()
    emu = link.port.emulator
    accel = robot.limits.max_accel_m_s2
    session = ControlSession(link, robot, make_controller("fapc", robot, cfg), tr.line(4.0, 0.5, accel, step_m=0.1),
                             cfg, origin=emu.plant.pose, emulator=emu,
                             planner_factory=lambda p: AvoidancePlanner(robot, cfg, p, 0.5, accel))
    record = session.run()
    link.close()
    end = record.rows[-1]
    arrived = math.dist((end["true_x_m"], end["true_y_m"]), (4.0, 0.0)) <= 0.05
    return dict(collisions=emu.collisions, clearance_cm=100 * min(r["clearance_m"] for r in record.rows),
                arrived=arrived, stopped=session.planner.stopped, detours=sum(e.kind == "detour" for e in session.planner.events),
                planner_max_us=max(record.planner_us))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--disturbed", action="store_true")
    args = parser.parse_args(argv)
    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, args.trials + 1):
            r = trial(random_world(pathlib.Path(tmp), seed), seed, args.disturbed, robot, cfg)
            ok = r["collisions"] == 0 and (r["arrived"] or r["stopped"])
            bad += not ok
            outcome = "arrived" if r["arrived"] else f"stopped: {r['stopped']}" if r["stopped"] else "neither"
            print(f"trial {seed:2}: {'ok ' if ok else 'BAD'} collisions {r['collisions']}, clearance "
                  f"{r['clearance_cm']:5.1f} cm, {r['detours']} detours, {outcome}, planner max {r['planner_max_us']:.0f} us")
    print(f"{args.trials - bad}/{args.trials} trials without collision, ending in arrival or a reasoned stop")
    return 0


if __name__ == "__main__":
    sys.exit(main())
