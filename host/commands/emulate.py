"""`kiwi emulate`: the emulated robot in real time on a pseudo-terminal (default) or a TCP port."""
from __future__ import annotations

import json
import sys

from host.commands import CliError
from host.commands.common import finite, output_file


def add_parser(subparsers):
    parser = subparsers.add_parser(
        "emulate", help="run the emulated robot on a pseudo-terminal or TCP port",
        description="Serve the emulated robot (firmware protocol, physics, sonars) in real time. With --pty "
                    "(default) it prints the device path to open with --port; with --tcp PORT it listens on "
                    "127.0.0.1:PORT (--port socket://127.0.0.1:PORT).")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="serve on a pseudo-terminal (default)")
    where.add_argument("--tcp", type=int, default=None, metavar="PORT", help="serve on TCP 127.0.0.1:PORT")
    parser.add_argument("--world", default="empty", metavar="FILE",
                        help="world TOML file or scenario name (default: empty)")
    parser.add_argument("--robot", default=None, metavar="FILE", help="robot description")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--latency-ms", type=float, default=10.0, help="Bluetooth delay each way (default 10)")
    parser.add_argument("--jitter-ms", type=float, default=3.0, help="delay standard deviation (default 3)")
    parser.add_argument("--loss", type=float, default=0.0, help="probability of losing a byte")
    parser.add_argument("--corrupt", type=float, default=0.0, help="probability of a flipped bit in a byte")
    parser.add_argument("--for", dest="duration", type=float, default=None, metavar="SECONDS",
                        help="stop after this long (default: until Ctrl-C)")
    parser.add_argument("--truth-log", default=None, metavar="FILE.jsonl",
                        help="write the ground-truth pose every 10 ms of emulated time")
    parser.add_argument("--firmware", default=None, metavar="FILE.elf",
                        help="run this AVR image under simavr in place of the Python firmware model "
                             "(e.g. build/megaatmega2560/firmware.elf; docs/firmware-in-the-loop.md)")
    parser.add_argument("--gdb", type=int, default=None, metavar="PORT",
                        help="with --firmware: start halted and wait for avr-gdb on TCP port PORT")
    parser.set_defaults(func=run)
    return parser


def build_emulator(args):
    from host.robot import DEFAULT_PATH
    from sim_device.channel import ChannelParams
    from sim_device.emulator import Emulator, EmulatorConfig

    for option, port in (("--tcp", args.tcp), ("--gdb", args.gdb)):
        if port is not None:
            finite(option, port, 0, 65535)
    finite("--latency-ms", args.latency_ms, 0, 5000, "ms")
    finite("--jitter-ms", args.jitter_ms, 0, 1000, "ms")
    finite("--loss", args.loss, 0, 0.99)
    finite("--corrupt", args.corrupt, 0, 0.99)
    channel = ChannelParams(latency_s=args.latency_ms / 1000, jitter_s=args.jitter_ms / 1000, loss=args.loss,
                            corrupt=args.corrupt)
    if args.gdb is not None and not args.firmware:
        raise CliError("--gdb needs --firmware (it debugs the AVR image)")
    config = EmulatorConfig(world=args.world, robot_path=args.robot or DEFAULT_PATH, seed=args.seed,
                            downlink=channel, uplink=channel, firmware_elf=args.firmware,
                            firmware_gdb_port=args.gdb)
    try:
        return Emulator(config)
    except FileNotFoundError as exc:
        if exc.filename is None:
            raise CliError(str(exc)) from None
        raise CliError(f"cannot read {exc.filename}: {exc.strerror}") from None
    except OSError as exc:
        raise CliError(f"cannot read {exc.filename}: {exc.strerror}") from None


def run(args) -> int:
    from sim_device.serve import PtyEndpoint, TcpEndpoint, serve

    if args.duration is not None:
        finite("--for", args.duration, 0, 1e7, "s")
    if args.truth_log:
        output_file("--truth-log", args.truth_log)
    emulator = build_emulator(args)
    try:
        endpoint = TcpEndpoint(args.tcp) if args.tcp is not None else PtyEndpoint()
    except OSError as exc:
        raise CliError(f"cannot serve: {exc.strerror or exc}") from None
    try:
        truth = open(args.truth_log, "w") if args.truth_log else None
    except OSError as exc:
        endpoint.close()
        emulator.close()
        raise CliError(f"--truth-log {args.truth_log}: cannot write: {exc.strerror or exc}") from None
    next_truth = [0.0]

    def record(emu):
        if truth is not None and emu.now >= next_truth[0]:
            x, y, phi = emu.plant.pose
            truth.write(json.dumps(dict(t_s=round(emu.now, 4), x_m=round(x, 5), y_m=round(y, 5),
                                        heading_rad=round(phi, 5), collisions=emu.collisions)) + "\n")
            next_truth[0] = emu.now + 0.01

    device = f"firmware image {args.firmware} under simavr" if args.firmware else "Python firmware model"
    print(f"kiwi emulator: world {emulator.world.name}, {device}, serving on {endpoint.describe()}", flush=True)
    try:
        serve(emulator, endpoint, args.duration, record)
    except KeyboardInterrupt:
        pass
    finally:
        endpoint.close()
        emulator.close()
        if truth is not None:
            truth.close()
    x, y, phi = emulator.plant.pose
    sys.stderr.write(f"kiwi emulator: stopped at {emulator.now:.2f} s; robot at x {x:.3f} m, y {y:.3f} m; "
                     f"collisions {emulator.collisions}\n")
    return 0
