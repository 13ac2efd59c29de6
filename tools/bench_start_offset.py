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
import host.control.session as session_module  # noqa: E402
from host.control.config import load_controller_config  # noqa: E402
from host.control.start_offset import StartOffset  # noqa: E402
from host.eval.avoidance_runs import avoidance_run  # noqa: E402
from host.link import Link  # noqa: E402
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
    offsets, phases = [], []

    class Kept(StartOffset):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            offsets.append(self)

    connect = Link.connect

    def connect_and_note(link, *a, **kw):
        result = connect(link, *a, **kw)
        phases.append(link.port.emulator._encoder_phase)  # noqa: SLF001 - the truth, for the comparison only
        return result

    session_module.StartOffset, Link.connect = Kept, connect_and_note
    errors = {"commanded motion": [], "polynomial": [], "first reading": []}
    ends, fit_us = [], []
    for seed in range(1, args.seeds + 1):
        record = avoidance_run("two_obstacles", seed, args.disturbed, robot, cfg)["record"]
        offset = offsets[-1]
        ideal = [p - 0.5 - f for p, f in zip(phases[-1], record.encoder_first_counts)]  # zero less first reading
        for name, shift in (("commanded motion", offset.fit(use_commands=True)),
                            ("polynomial", offset.fit(use_commands=False)), ("first reading", (0.0, 0.0, 0.0))):
            errors[name] += [s - i for s, i in zip(shift, ideal)]
        end = record.rows[-1]
        ends.append(100 * (end["y_m"] - end["true_y_m"]))
        fit_us.append(record.start_offset_us)
        print(f"seed {seed:2}: zero off by {', '.join(f'{e:+.2f}' for e in errors['commanded motion'][-3:])} counts; "
              f"lateral odometry error at the end {ends[-1]:+.2f} cm; fit {record.start_offset_us:.0f} us", flush=True)
    print(f"{'disturbed' if args.disturbed else 'nominal'}, {args.seeds} seeds, the zero's error RMS: " +
          ", ".join(f"{name} {rms(e):.3f} counts" for name, e in errors.items()))
    print(f"lateral odometry error at the end: RMS {rms(ends):.2f} cm, at most {max(map(abs, ends)):.2f} cm; "
          f"the fit took {min(fit_us):.0f}-{max(fit_us):.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
