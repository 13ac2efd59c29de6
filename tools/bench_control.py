"""Controller step time: median and percentiles of one FAPC (and baseline) step on this machine.

Each controller with its tuned config where config/tuned (kiwi tune) holds one (laid over config/controller.toml), as kiwi eval
--tuned runs it (the MPC's horizon is one of the tuned values). Prints figures; asserts nothing.
Usage: python tools/bench_control.py [--tuned DIR | --hand-set]
"""
import argparse
import pathlib
import statistics
import sys
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

from host.control.config import load_controller_config  # noqa: E402
from host.eval.runner import run_case  # noqa: E402
from host.eval.tuning import load_tuned  # noqa: E402
from host.robot import load_robot  # noqa: E402


ROOT = pathlib.Path(__file__).resolve().parent.parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tuned", default=str(ROOT / "config" / "tuned"), metavar="DIR")
    parser.add_argument("--hand-set", action="store_true", help="every controller on config/controller.toml")
    args = parser.parse_args()
    robot = load_robot()
    for controller in ("fapc", "pid", "pdc", "mpc", "mrac", "open"):
        tuned = pathlib.Path(args.tuned) / f"{controller}.toml"
        path = tuned if tuned.is_file() and not args.hand_set else None
        cfg = load_tuned(path, controller) if path else load_controller_config()
        steps = []
        for scenario in ("line", "ellipse", "figure8"):
            _, record, _ = run_case(controller, scenario, "combined-40%", robot, cfg)
            steps += record.step_us
        steps.sort()
        q = lambda f: steps[min(len(steps) - 1, int(f * len(steps)))]  # noqa: E731
        target = 200 if controller == "fapc" else 1000  # issue 24: FAPC as before, every baseline <= 1 ms
        print(f"{controller:5} step: median {statistics.median(steps):6.1f} us, p95 {q(0.95):6.1f} us, p99 {q(0.99):6.1f} us, "
              f"max {steps[-1]:7.1f} us over {len(steps)} steps "
              f"({100 * statistics.median(steps) / 15000:.2f}% of the 15 ms period; target <= {target} us median; "
              f"config/controller.toml{' + ' + str(path.relative_to(ROOT)) if path else ''})")


if __name__ == "__main__":
    main()
