"""Cost of the emulator's physics step and sonar reading on this machine (pure Python)."""
from __future__ import annotations

import math
import random
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim_device.physics import MotorParams, Plant, PlantParams  # noqa: E402
from sim_device.sonar_model import SonarArray  # noqa: E402
from host.world.load import load_world, scenario_path, world_from_dict  # noqa: E402


def _best_of(fn, calls: int, repeats: int = 5) -> float:
    """Seconds per call, the best of several runs (the least disturbed by the OS)."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def _clutter():
    """25 obstacles: 12 pillars, 3 boxes and 10 walls (22 segments)."""
    circles = [{"x_m": 1.0 + 0.4 * i, "y_m": 0.6 * ((i % 3) - 1), "radius_m": 0.1} for i in range(12)]
    boxes = [{"points": [[x, 1.5], [x + 0.3, 1.5], [x + 0.3, 1.8], [x, 1.8]]} for x in (0.5, 1.5, 2.5)]
    walls = [{"x1_m": -1.0 + 0.6 * i, "y1_m": -2.0, "x2_m": -0.7 + 0.6 * i, "y2_m": -2.2} for i in range(10)]
    return world_from_dict({"name": "clutter", "description": "benchmark", "start": {"x_m": 0.0, "y_m": 0.0},
                            "circle": circles, "polygon": boxes, "wall": walls}, "clutter")


def main() -> None:
    robot = tomllib.loads((ROOT / "config" / "robot.toml").read_text())
    params = PlantParams.from_robot_toml(robot)
    for noise in (0.0, 0.02):
        plant = Plant(params, MotorParams.from_robot_toml(robot, noise_std=noise))
        for dt_s in (0.001, 0.005):
            cost = _best_of(lambda: plant.step(dt_s, (170, 90, 140)), 20000)
            print(f"physics step dt={dt_s * 1e3:.0f} ms noise_std={noise}: {cost * 1e6:5.2f} us/step, "
                  f"{cost * 1e6 / (dt_s * 1e3):5.2f} us per simulated ms")
    icy = Plant(PlantParams.from_robot_toml(robot, mu=0.05), MotorParams.from_robot_toml(robot))
    count = [0]

    def sliding_step():
        count[0] += 1  # full forward / full reverse every 0.5 s on ice: the wheels keep sliding
        icy.step(0.001, (254, 0, 254) if count[0] // 500 % 2 else (0, 254, 0))
    cost = _best_of(sliding_step, 20000)
    print(f"physics step dt=1 ms, wheels sliding ({icy.saturated}): {cost * 1e6:5.2f} us/step")

    # The emulator steps to its next event, so dt varies and the per-dt caches miss.
    varying = Plant(params, MotorParams.from_robot_toml(robot, noise_std=0.02))
    pick = random.Random(2)
    cost = _best_of(lambda: varying.step(pick.uniform(0.0001, 0.015), (170, 90, 140)), 20000)
    print(f"physics step, dt uniform in 0.1-15 ms (cache misses): {cost * 1e6:5.2f} us/step, "
          f"{cost * 1e6 / 7.55:5.2f} us per simulated ms (mean dt 7.55 ms)")

    sonar = SonarArray.from_robot_toml(robot)
    rng = random.Random(1)
    cases = [(load_world(scenario_path("two_obstacles")), (0.6, 0.0, 0.0)),
             (load_world(scenario_path("room")), (0.8, 0.8, 0.3)),
             (_clutter(), (0.8, 0.2, 0.0))]
    for world, (x, y, heading) in cases:
        k = [0]

        def reading():
            k[0] += 1
            sonar.read(world, x, y, heading + 0.01 * k[0], k[0] % 6, rng)
        print(f"sonar reading, {world.name} ({len(world.circles)} circles, {len(world.segments)} segments): "
              f"{_best_of(reading, 20000) * 1e6:5.2f} us")


if __name__ == "__main__":
    main()
