"""Benchmarks: codec encode+decode per frame, and the lockstep emulator with the host's loop, bare and full.

Bare: odometry and a fixed command, the emulator's and the link's own cost. Full: the run as
`kiwi demo` makes it (FAPC, the avoidance planner, the paper's two-obstacle track). Prints
figures; asserts nothing (the targets are judged from the figures).
Usage: python tools/bench.py [--seconds 20]
"""
import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

import sim_device  # noqa: E402
from host.kinematics import Kinematics, Odometry  # noqa: E402
from host.link import Link  # noqa: E402
from host.protocol import frames as fr  # noqa: E402
from host.protocol import messages as msg  # noqa: E402
from host.robot import load_robot  # noqa: E402


def bench_codec(n=20000):
    state = msg.State(1234, 5, 0x10, (100, -200, 300), msg.SonarReading(2, 87, False, 9))
    decoder_up, decoder_down = fr.FrameDecoder(fr.UPLINK), fr.FrameDecoder(fr.DOWNLINK)
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for i in range(n):
            decoder_down.feed(msg.encode_set(i, (127, 140, 100)))
            [frame] = decoder_up.feed(fr.encode_frame(fr.Type.STATE, i, state.to_payload()))
            msg.State.from_payload(frame.payload)
        runs.append((time.perf_counter() - t0) / (2 * n) * 1e6)
    return min(runs), statistics.median(runs)


def bench_lockstep(seconds):
    sim_device.register()
    robot = load_robot()
    kin = Kinematics(robot)
    link = Link.open("emu://two_obstacles?seed=1")
    link.connect()
    first = link.next_sample(0.1)
    odometry = Odometry(robot, counts=first.counts)
    targets = kin.targets_from_wheel_speeds(kin.wheel_speeds_from_body_twist(0.2, 0.0, 0.0))
    steps = 0
    t0 = time.perf_counter()
    start = link.clock()
    while link.clock() - start < seconds:
        sample = link.latest_sample(0.1)
        odometry.update(sample.counts, sample.t_mcu_s)
        link.send_targets(targets)
        steps += 1
    wall = time.perf_counter() - t0
    return seconds / wall, wall / steps * 1e6, steps


def bench_full_loop(seeds):
    """The paper's two-obstacle run (FAPC with avoidance), lockstep: simulated over wall seconds."""
    from host.control.config import load_controller_config
    from host.planner import trajectory as tr
    from host.run import RunSpec, run

    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    accel = robot.limits.max_accel_m_s2
    ratios, per_cycle = [], []
    for seed in range(1, seeds + 1):
        t0 = time.perf_counter()
        outcome = run(RunSpec(robot, cfg, f"emu://two_obstacles?seed={seed}", reference=tr.line(4.0, 0.5, accel, step_m=0.1),
                              avoid=True, planner_speed_m_s=0.5, planner_accel_m_s2=accel))
        wall = time.perf_counter() - t0
        rows = outcome.record.rows
        simulated = rows[-1]["t_s"] - rows[0]["t_s"]
        ratios.append(simulated / wall)
        per_cycle.append(wall / len(rows) * 1e6)
    return min(ratios), statistics.median(ratios), statistics.median(per_cycle)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seeds", type=int, default=4, help="full-loop runs (default 4)")
    args = parser.parse_args(argv)
    best, median = bench_codec()
    print(f"codec: encode + decode {best:.1f} us per frame (best of 5), {median:.1f} us median (target <= 20 us)")
    ratio, per_cycle, steps = bench_lockstep(args.seconds)
    print(f"lockstep emulator + host loop, {args.seconds:g} s run: {ratio:.0f}x real time "
          f"({per_cycle:.0f} us per 15 ms cycle, {steps} cycles; target >= 100x)")
    worst, median, cycle = bench_full_loop(args.seeds)
    print(f"lockstep, the full loop (FAPC + avoidance planner, the two-obstacle run, seeds 1-{args.seeds}): "
          f"{median:.0f}x real time median, {worst:.0f}x the slowest ({cycle:.0f} us per cycle)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
