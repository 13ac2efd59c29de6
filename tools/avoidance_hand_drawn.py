"""The project's drawn stroke with two obstacles on its curves, seed by seed: arrivals, contacts, clearance, rejoins.

Issue 19's target: `scenarios/trajectories/hand_drawn.csv` with 0.15 m obstacles on it at 0.3 and
0.5 m/s, `kiwi run`'s acceleration, arrives (the true position within 3 cm of the end,
host/eval/run_report.py) without contact in every seed 1-24. The obstacles stand on the stroke
at arc lengths 1.2 m and 2.3 m, both on its tightest bends. Prints figures; asserts nothing.
Usage: python tools/avoidance_hand_drawn.py [--seeds 24] [--speeds 0.3,0.5] [--jobs 2]
"""
import argparse
import concurrent.futures
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

STROKE = "scenarios/trajectories/hand_drawn.csv"
OBSTACLES = ((1.2, 0.15), (2.3, 0.15))  # (arc length along the stroke, radius), metres


def one_run(seed: int, speed_m_s: float) -> dict:
    import sim_device
    from host.control.config import load_controller_config
    from host.eval.run_report import run_report
    from host.planner.path_geometry import PathIndex
    from host.planner.references import load_reference
    from host.robot import load_robot
    from host.run import RunSpec, run

    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    reference = load_reference(STROKE, speed_m_s, robot)
    index = PathIndex(reference.xy)
    lines = ['name = "hand_drawn_obstacles"', 'description = "the drawn stroke, two obstacles on it"', "[start]",
             "x_m = 0.0", "y_m = 0.0", "heading_deg = 0.0"]
    for s, radius in OBSTACLES:
        x, y = index.point_at(s, 0.0)
        lines += ["[[circle]]", f"x_m = {x:.3f}", f"y_m = {y:.3f}", f"radius_m = {radius:.3f}"]
    with tempfile.TemporaryDirectory() as folder:
        world = pathlib.Path(folder) / "world.toml"
        world.write_text("\n".join(lines) + "\n")
        outcome = run(RunSpec(robot, cfg, f"emu://{world}?seed={seed}", reference=STROKE, speed_m_s=speed_m_s,
                              avoid=True, planner_speed_m_s=speed_m_s))
    report = run_report(outcome.record, outcome.planner, outcome.emulator)
    rejoins = [d["rejoin"]["error_cm"] for d in report["detours"] if d["rejoin"] is not None]
    return dict(seed=seed, speed=speed_m_s, arrived=report["arrived"], collisions=report["collisions"],
                clearance_cm=report["min_clearance_cm"], stop=report["safe_stop"], rejoins_cm=rejoins,
                end_cm=report["end_error_cm"], time_s=report["arrival_s"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=24)
    parser.add_argument("--speeds", default="0.3,0.5")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    speeds = [float(v) for v in args.speeds.split(",")]
    cases = [(seed, speed) for speed in speeds for seed in range(1, args.seeds + 1)]
    with concurrent.futures.ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(one_run, *zip(*cases)))
    for speed in speeds:
        mine = [r for r in results if r["speed"] == speed]
        for r in mine:
            rejoins = ", ".join(f"{e:.2f} cm" for e in r["rejoins_cm"]) or "none (the detour ends at the end)"
            outcome = f"arrived at {r['time_s']:.2f} s" if r["arrived"] else \
                f"NOT arrived ({r['end_cm']:.1f} cm from the end{'; ' + r['stop']['reason'] if r['stop'] else ''})"
            print(f"{speed:.1f} m/s seed {r['seed']:2d}: {outcome}, contacts {r['collisions']}, "
                  f"clearance {r['clearance_cm']:.1f} cm, rejoins {rejoins}")
        arrived = sum(r["arrived"] and r["collisions"] == 0 for r in mine)
        clear = [r["clearance_cm"] for r in mine]
        print(f"{speed:.1f} m/s: {arrived} of {len(mine)} seeds arrive without contact; contacts in "
              f"{sum(r['collisions'] > 0 for r in mine)}; clearance {min(clear):.1f}-{max(clear):.1f} cm\n")


if __name__ == "__main__":
    main()
