"""Prints the link's byte budget: frame sizes, time on the wire, and load per control cycle.

Sizes come from the codec (host/protocol), the same constants the firmware is tested against.
Usage: python tools/protocol_budget.py [--baud 9600] [--period-ms 15]
"""
import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from host.protocol.frames import DOWNLINK, UPLINK, Type, frame_length  # noqa: E402
from host.protocol.raw import RAW_PACKET_BYTES, RAW_REPLY_BYTES  # noqa: E402

BITS_PER_BYTE = 10  # 8N1: start, 8 data, stop


def byte_ms(baud):
    return BITS_PER_BYTE * 1000.0 / baud


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baud", type=int, default=9600)
    parser.add_argument("--period-ms", type=float, default=15.0)
    args = parser.parse_args(argv)
    if args.baud <= 0 or args.period_ms <= 0:
        parser.error("baud and period must be positive")
    ms = byte_ms(args.baud)
    capacity = args.period_ms / ms
    print(f"link {args.baud} baud 8N1: {ms:.3f} ms per byte, {capacity:.1f} bytes per {args.period_ms:g} ms "
          "in each direction (full duplex)")
    print(f"{'frame':<28}{'dir':>5}{'bytes':>7}{'ms':>8}")
    rows = [("SET / SET_REPORT (mode 2/3)", DOWNLINK, Type.SET), ("REPORT (mode 1)", DOWNLINK, Type.REPORT),
            ("STOP", DOWNLINK, Type.STOP), ("SET_PERIOD", DOWNLINK, Type.SET_PERIOD),
            ("SONAR_ORDER", DOWNLINK, Type.SONAR_ORDER),
            ("IDENTIFY request", DOWNLINK, Type.IDENTIFY), ("STATE (telemetry)", UPLINK, Type.STATE),
            ("IDENTIFY reply", UPLINK, Type.IDENTIFY), ("STATS reply", UPLINK, Type.STATS)]
    for name, direction, type_ in rows:
        n = frame_length(direction, type_)
        print(f"{name:<28}{direction:>5}{n:>7}{n * ms:>8.2f}")
    print(f"{'raw packet (paper)':<28}{'down':>5}{RAW_PACKET_BYTES:>7}{RAW_PACKET_BYTES * ms:>8.2f}")
    print(f"{'raw reply (paper)':<28}{'up':>5}{RAW_REPLY_BYTES:>7}{RAW_REPLY_BYTES * ms:>8.2f}")
    down = frame_length(DOWNLINK, Type.SET)
    up = frame_length(UPLINK, Type.STATE)
    print(f"per {args.period_ms:g} ms cycle: downlink one SET = {down} B = {down * ms:.2f} ms "
          f"({100 * down / capacity:.0f}% of the direction); uplink one STATE = {up} B = {up * ms:.2f} ms "
          f"({100 * up / capacity:.0f}%)")
    serial = down + up
    verdict = "fits" if serial * ms <= args.period_ms else "does NOT fit"
    print(f"request then reply in series: {serial} B = {serial * ms:.2f} ms: {verdict} in {args.period_ms:g} ms; "
          "MCU-timed streaming overlaps the two directions")
    raw = RAW_PACKET_BYTES + RAW_REPLY_BYTES
    print(f"paper's raw mode 3 exchange: {raw} B = {raw * ms:.2f} ms per sample")
    return 0


if __name__ == "__main__":
    sys.exit(main())
