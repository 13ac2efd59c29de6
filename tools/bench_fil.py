"""Benchmark of the firmware in the loop: how fast the AVR image runs with the physics, against real time.

Prints figures; asserts nothing (the target, >= 1x real time, is judged from them).
Usage: python tools/bench_fil.py [--seconds 20] [--elf build/megaatmega2560/firmware.elf]
"""
import argparse
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

import sim_device  # noqa: E402
from host.kinematics import Kinematics, Odometry  # noqa: E402
from host.link import Link  # noqa: E402
from host.robot import load_robot  # noqa: E402
from sim_device.fil_device import DEFAULT_ELF, FirmwareInTheLoop  # noqa: E402
from sim_device.firmware_model import FirmwareParams  # noqa: E402


def bench_image_alone(elf, seconds):
    """The harness and simavr with nothing else: 100 ms runs, no echoes, wheels still."""
    fil = FirmwareInTheLoop(elf, FirmwareParams(), lambda t, data: None, lambda sensor, pose: 18500.0,
                            lambda: (0.0, 0.0, 0.0), lambda: (0, 0, 0), quantum_s=0.1)
    t0 = time.perf_counter()
    t = 0.0
    while t < seconds:
        t += 0.1
        fil.service(t)
    wall = time.perf_counter() - t0
    fil.close()
    return seconds / wall


def bench_scenario(elf, seconds):
    """The host's loop driving through the two-obstacle world in lockstep: physics, sonar ray
    casts, both link directions, a SET per STATE, 1 ms quanta."""
    sim_device.register()
    robot = load_robot()
    kin = Kinematics(robot)
    url = "emu://two_obstacles?seed=1" + (f"&firmware={elf}" if elf else "")
    link = Link.open(url)
    link.connect()
    first = link.next_sample(0.1)
    odometry = Odometry(robot, counts=first.counts)
    targets = kin.targets_from_wheel_speeds(kin.wheel_speeds_from_body_twist(0.2, 0.0, 0.0))
    t0 = time.perf_counter()
    start = link.clock()
    while link.clock() - start < seconds:
        sample = link.latest_sample(0.1)
        odometry.update(sample.counts, sample.t_mcu_s)
        link.send_targets(targets)
    wall = time.perf_counter() - t0
    fw = link.port.emulator.firmware
    link.close()
    return seconds / wall, wall, fw


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--elf", default=str(DEFAULT_ELF))
    args = parser.parse_args(argv)
    print(f"AVR image alone under the harness (100 ms runs): {bench_image_alone(args.elf, args.seconds):.2f}x real time")
    ratio, wall, fw = bench_scenario(args.elf, args.seconds)
    s = fw.stats
    print(f"firmware-in-the-loop scenario (two_obstacles, host loop, {args.seconds:g} s): {ratio:.2f}x real time "
          f"(target >= 1x); of {wall:.2f} s wall, {s.harness_wait_s:.2f} s in the harness, "
          f"{wall - s.harness_wait_s:.2f} s in Python; {s.round_trips / args.seconds:.0f} round trips per "
          f"simulated second, {s.triggers} sonar pings")
    ratio_py, _, _ = bench_scenario(None, args.seconds)
    print(f"same scenario with the Python firmware model: {ratio_py:.0f}x real time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
