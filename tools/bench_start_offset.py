"""The encoders' sub-count zero on the paper's two-obstacle run: how far each fit is from the emulator's phase.

Prints figures; asserts nothing. Usage: python tools/bench_start_offset.py [--seeds 12] [--disturbed]
For each seed, FAPC with avoidance on scenarios/two_obstacles.toml (host/eval/avoidance_runs.py);
the zero the session fitted to the commanded motion, the polynomial fitted to the same counts and
the first reading are compared with the emulator's encoder phase (the truth, which only the
emulator knows), and the lateral odometry error at the end of the track with the ground truth.
"""
import argparse
import math
import pathlib
import sys
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
warnings.filterwarnings("ignore")

import sim_device  # noqa: E402
from host.control.config import load_controller_config  # noqa: E402
from host.eval.avoidance_runs import avoidance_run  # noqa: E402
from host.robot import load_robot  # noqa: E402


def rms(values) -> float:
    return math.sqrt(sum(v * v for v in values) / len(values))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=12)
    parser.add_argument("--disturbed", action="store_true")
    args = parser.parse_args(argv)
    sim_device.register()
    robot, cfg = load_robot(), load_controller_config()
    errors = {"commanded motion": [], "polynomial": [], "first reading": []}
    ends, fit_us = [], []
    for seed in range(1, args.seeds + 1):
        run = avoidance_run("two_obstacles", seed, args.disturbed, robot, cfg)
        record, offset = run["record"], run["record"].start_offset
        ideal = [z - f for z, f in zip(run["encoder_zero_truth"], record.encoder_first_counts)]  # zero less first reading
        for name, shift in (("commanded motion", offset.fit(use_commands=True)),
                            ("polynomial", offset.fit(use_commands=False)), ("first reading", (0.0, 0.0, 0.0))):
            errors[name] += [s - i for s, i in zip(shift, ideal)]
        end = record.rows[-1]
        ends.append(100 * (end["y_m"] - end["true_y_m"]))
        fit_us.append(offset.fit_us)
        print(f"seed {seed:2}: zero off by {', '.join(f'{e:+.2f}' for e in errors['commanded motion'][-3:])} counts; "
              f"lateral odometry error at the end {ends[-1]:+.2f} cm; fit {offset.fit_us:.0f} us", flush=True)
    print(f"{'disturbed' if args.disturbed else 'nominal'}, {args.seeds} seeds, the zero's error RMS: " +
          ", ".join(f"{name} {rms(e):.3f} counts" for name, e in errors.items()))
    print(f"lateral odometry error at the end: RMS {rms(ends):.2f} cm, at most {max(map(abs, ends)):.2f} cm; "
          f"the fit took {min(fit_us):.0f}-{max(fit_us):.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
