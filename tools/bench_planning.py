"""Benchmark of issue 5's planning target (<= 1 ms per control cycle): the avoidance planner's time per cycle.

Runs the paper's two-obstacle experiment (as `kiwi demo` does) for each seed, nominal and under
the combined disturbances (motors 40 % weak and 40 % strong), on open floor and in the room,
and times the planner's work in every control cycle: its update (what the session's and the
demo's planning figures time), by the wall clock (what the control loop waits) and by the
thread's CPU clock (its own work, without what the machine's other processes take from it);
and, apart, the CPU time of the cycle's queries of it (the reference, several times a cycle
for the controller, and the sonar order). Prints figures; asserts nothing (the target is judged
from them).
Usage: python tools/bench_planning.py [--seeds 4]
"""
import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

import sim_device  # noqa: E402
from host.control.config import load_controller_config  # noqa: E402
from host.eval.avoidance_runs import avoidance_run  # noqa: E402
from host.world.load import load_world, scenario_path  # noqa: E402
from host.planner.avoidance import AvoidancePlanner  # noqa: E402
from host.robot import load_robot  # noqa: E402

CASES = [("two_obstacles", "none"), ("two_obstacles", "combined-40%"), ("two_obstacles", "combined+40%"),
         ("two_obstacles_lab", "none"), ("two_obstacles_lab", "combined-40%"), ("two_obstacles_lab", "combined+40%")]


class TimedPlanner(AvoidancePlanner):
    """The planner, each update timed by the wall clock and by the thread's CPU clock, and the
    queries between two updates by the CPU clock."""

    def __init__(self, *args):
        self.queries_ns, self.query_cycles = 0, []  # CPU time of reference() and sonar_order() per cycle
        super().__init__(*args)
        self.cycles = []  # (wall us, cpu us, what the cycle did)

    def reference(self, t):
        start = time.thread_time_ns()
        try:
            return super().reference(t)
        finally:
            self.queries_ns += time.thread_time_ns() - start

    def sonar_order(self, t, pose):
        start = time.thread_time_ns()
        try:
            return super().sonar_order(t, pose)
        finally:
            self.queries_ns += time.thread_time_ns() - start

    def update(self, *args):
        self.query_cycles.append(self.queries_ns / 1e3)
        self.queries_ns = 0
        events = len(self.events)
        pending = self._pending is not None
        wall, cpu = time.perf_counter_ns(), time.thread_time_ns()
        super().update(*args)
        cpu, wall = time.thread_time_ns() - cpu, time.perf_counter_ns() - wall
        self.queries_ns = 0  # the update's own calls of them are in its time
        what = "+".join(e.kind for e in self.events[events:]) or ("speed profile" if pending else "")
        self.cycles.append((wall / 1e3, cpu / 1e3, what))


def run_case(world: str, disturbance: str, seed: int, robot, cfg) -> tuple[list, list]:
    """One run of the paper's experiment: the timed planner's cycles and the queries after each."""
    planner = avoidance_run(world, seed, disturbance != "none", robot, cfg, disturbance=disturbance,
                            room=load_world(scenario_path(world)), planner_class=TimedPlanner)["planner"]
    # The queries recorded at update k + 1 were asked in cycle k, after its update.
    return planner.cycles, planner.query_cycles[1:] + [planner.queries_ns / 1e3]


def quantile(values, q):
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    args = parser.parse_args(argv)
    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    everything, queries = [], []
    print(f"{'world':<18}{'disturbance':<14}{'cycles':>7}  {'wall us: median':>15} {'p99':>6} {'max':>6} {'>1ms':>5}"
          f"  {'cpu us: median':>14} {'p99':>6} {'max':>6}  slowest cycle (cpu)")
    for world, disturbance in CASES:
        cycles = []
        for seed in range(1, args.seeds + 1):
            timed, asked = run_case(world, disturbance, seed, robot, cfg)
            cycles += timed
            queries += asked
        everything += cycles
        wall, cpu = [c[0] for c in cycles], [c[1] for c in cycles]
        slowest = max(cycles, key=lambda c: c[1])
        print(f"{world:<18}{disturbance:<14}{len(cycles):>7}  {statistics.median(wall):>15.0f}"
              f" {quantile(wall, 0.99):>6.0f} {max(wall):>6.0f} {sum(w > 1000 for w in wall):>5}"
              f"  {statistics.median(cpu):>14.0f} {quantile(cpu, 0.99):>6.0f} {max(cpu):>6.0f}"
              f"  {slowest[2] or 'tracking'}")
    wall, cpu = [c[0] for c in everything], [c[1] for c in everything]
    print(f"all {len(everything)} cycles: wall median {statistics.median(wall):.0f} us,"
          f" p99.9 {quantile(wall, 0.999):.0f}, max {max(wall):.0f}, {sum(w > 1000 for w in wall)} over 1 ms;"
          f" cpu median {statistics.median(cpu):.0f} us, p99.9 {quantile(cpu, 0.999):.0f}, max {max(cpu):.0f},"
          f" {sum(c > 1000 for c in cpu)} over 1 ms")
    by_kind = {}
    for w, c, what in everything:
        by_kind.setdefault(what or "tracking", []).append(c)
    whole = [c[1] + q for c, q in zip(everything, queries)]
    print(f"the queries after each update (reference, sonar order), cpu: median {statistics.median(queries):.0f} us, "
          f"p99.9 {quantile(queries, 0.999):.0f}, max {max(queries):.0f}; update and queries together: median "
          f"{statistics.median(whole):.0f} us, p99.9 {quantile(whole, 0.999):.0f}, max {max(whole):.0f}, "
          f"{sum(w > 1000 for w in whole)} over 1 ms")
    print("cpu us by what the cycle did: " + "; ".join(
        f"{k} {len(v)} cycles, median {statistics.median(v):.0f}, max {max(v):.0f}"
        for k, v in sorted(by_kind.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
