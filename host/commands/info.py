"""`kiwi info`: identify the robot, watch its telemetry for a moment, print link and MCU statistics."""
from __future__ import annotations

import json
import sys

from host.commands.common import add_port_options, finite, open_link
from host.link import Sample
from host.raw_probe import RAW_WARNING, RawProtocolRobot
from host.robot import load_robot


def add_parser(subparsers):
    parser = subparsers.add_parser("info", help="identify the robot and print link statistics",
                                   description="Identify the robot at --port, watch its telemetry, and print "
                                               "what it is and how the link performs. Moves nothing.")
    add_port_options(parser)
    parser.add_argument("--listen", type=float, default=1.0, metavar="SECONDS",
                        help="how long to watch the telemetry (default 1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)
    return parser


def run(args) -> int:
    robot = load_robot(args.robot)
    finite("--listen", args.listen, 0.0, 3600.0, "s")
    try:
        link = open_link(args, robot)
    except RawProtocolRobot as raw:
        return _report_raw(args, raw)
    try:
        ident = link.identify
        end = link.clock() + args.listen
        samples = []
        while link.clock() < end:
            sample = link.wait_for(Sample, end - link.clock())
            if sample is not None:
                samples.append(sample)
        link.request_stats()
        mcu = link.wait_for(dict, 1.0)
        report = dict(
            port=link.name, firmware=".".join(map(str, ident.firmware_version)), protocol=ident.protocol_version,
            build_id=f"{ident.build_id:08x}", telemetry_period_ms=ident.telemetry_period_ms,
            command_timeout_ms=ident.command_timeout_ms, baud=ident.link_baud,
            sonar_angles_deg=list(ident.sonar_angles_deg), wheel_angles_deg=list(ident.wheel_angles_deg),
            reset_cause=ident.reset_cause_names(), holding=samples[-1].holding if samples else None,
            samples=len(samples), link=link.summary(), mcu=mcu)
        if len(samples) >= 2:
            span = samples[-1].t_mcu_s - samples[0].t_mcu_s
            report["measured_period_ms"] = round(1000 * span / (len(samples) - 1), 3)
    finally:
        link.close()
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{report['port']}: kiwi firmware {report['firmware']} (build {report['build_id']}), "
          f"protocol {report['protocol']}, {report['baud']} baud")
    print(f"  telemetry every {report['telemetry_period_ms']} ms (measured "
          f"{report.get('measured_period_ms', '-')} ms over {report['samples']} samples); "
          f"safety stop after {report['command_timeout_ms']} ms; last reset: {', '.join(report['reset_cause'])}")
    print(f"  sonars at {report['sonar_angles_deg']} deg; wheels at {report['wheel_angles_deg']} deg; "
          f"motors {'held at neutral' if report['holding'] else 'commanded'}")
    print("  link: " + ", ".join(f"{k} {v}" for k, v in report["link"].items()))
    if mcu:
        print("  mcu: " + ", ".join(f"{k} {v}" for k, v in mcu.items()))
    else:
        print("  mcu: no STATS reply")
    return 0


def _report_raw(args, raw: RawProtocolRobot) -> int:
    """A raw-protocol robot: the warning, then what its mode 1 reply says."""
    sys.stderr.write(f"kiwi info: warning: {raw.name} {RAW_WARNING}\n")
    reply = raw.reply
    report = dict(port=raw.name, protocol="raw", sonar_cm=list(reply.sonar_cm),
                  wheel_counts_per_s=list(reply.wheel_counts_per_s))
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{raw.name}: the paper's raw 4-byte protocol (no IDENTIFY, no telemetry, no integrity check)")
    print(f"  sonars {['-' if d is None else d for d in reply.sonar_cm]} cm; "
          f"wheels {list(reply.wheel_counts_per_s)} counts/s")
    return 0
