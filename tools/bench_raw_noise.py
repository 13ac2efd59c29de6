"""What continuous random noise does to the raw-protocol image (megaatmega2560_raw) under simavr.

Random bytes reach the MCU's RX pin back to back at the link's byte rate (960 B/s at 9600 baud),
as from a radio that lost its peer or a module left open in the wrong mode. The real AVR image
drives the emulated robot in an empty world (docs/firmware-in-the-loop.md); per seed the tool
prints the motion packets the raw parser forms from the noise (the host's model of the parser,
host/protocol/raw.py, on the same bytes), the Mini SSC target changes the image made, the largest
and mean target excursion from neutral, and the robot's path length and net displacement. Then a
real host's stream (one mode 2 packet per 15 ms loop asking for full speed) shows what the limit
costs it: the time from its first packet to all three motors at full target.

Prints figures; asserts nothing. docs/protocol.md quotes them.
Usage: python tools/bench_raw_noise.py [--elf build/megaatmega2560_raw/firmware.elf] [--seconds 3]
       [--seeds 1-8] [--confirm]
"""
import argparse
import math
import pathlib
import random
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from host.protocol import raw  # noqa: E402
from host.protocol.messages import MAX_TARGET as FULL, NEUTRAL_TARGET as NEUTRAL  # noqa: E402
from host.robot import load_robot  # noqa: E402
from sim_device.channel import ChannelParams  # noqa: E402
from sim_device.emulator import Emulator, EmulatorConfig  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
DEFAULT_ELF = ROOT / "build" / "megaatmega2560_raw" / "firmware.elf"
HOST_PERIOD_S = load_robot().link.telemetry_period_s  # the paper's 15 ms control loop (config/robot.toml)
CHUNK_BYTES = 10  # a radio delivers bytes in small bursts; back to back at the RX pin either way


def _emulator(elf: str, seed: int) -> Emulator:
    # No jitter on the downlink: the noise reaches the RX pin as one continuous stream, so the
    # image's gap resync never fires and every byte counts (the worst case for the parser).
    steady = ChannelParams(latency_s=0.010, jitter_s=0.0)
    return Emulator(EmulatorConfig(world="empty", seed=seed, firmware_elf=elf, downlink=steady))


def _excursion(log, t_end: float) -> tuple[int, float]:
    """Largest |target - 127| over the run, and its time mean over the three wheels."""
    current = [NEUTRAL] * 3
    last_t, area, peak = 0.0, 0.0, 0
    for t, channel, target in sorted(log):
        if not 0 <= channel < 3 or t > t_end:
            continue
        area += (t - last_t) * sum(abs(c - NEUTRAL) for c in current) / 3
        last_t = t
        current[channel] = target
        peak = max(peak, abs(target - NEUTRAL))
    area += (t_end - last_t) * sum(abs(c - NEUTRAL) for c in current) / 3
    return peak, area / t_end


def noise_run(elf: str, seed: int, seconds: float) -> dict:
    emu = _emulator(elf, seed)
    try:
        rng = random.Random(seed)
        byte_s = emu.downlink.params.byte_time_s
        noise = bytes(rng.randrange(256) for _ in range(int(seconds / byte_s)))
        x0, y0, phi0 = emu.plant.pose
        for i in range(0, len(noise), CHUNK_BYTES):
            emu.host_write(noise[i:i + CHUNK_BYTES])
            emu.advance_to(emu.now + CHUNK_BYTES * byte_s)
        emu.advance_to(emu.now + 0.05)  # the last bytes cross the radio
        t_end = emu.now
        decoder = raw.RawPacketDecoder()
        packets = decoder.feed(noise)
        motion = sum(1 for p in packets if p[0] in (raw.MODE_SET, raw.MODE_SET_REPORT))
        log = list(emu.firmware.maestro_log)
        changes = _changes(log)
        peak, mean = _excursion(log, t_end)
        x, y, phi = emu.plant.pose
        return dict(seed=seed, motion_per_s=motion / seconds, changes=changes, peak=peak, mean=mean,
                    path_m=emu.plant.distance_m, net_m=math.hypot(x - x0, y - y0),
                    turn_deg=abs(math.degrees(phi - phi0)))
    finally:
        emu.close()


def _changes(log) -> int:
    """Mini SSC packets that changed a wheel's target (the refreshes repeat the same target)."""
    current, n = [NEUTRAL] * 3, 0
    for _, channel, target in log:
        if 0 <= channel < 3 and target != current[channel]:
            current[channel] = target
            n += 1
    return n


def host_ramp(elf: str, repeat: int) -> tuple[float, int]:
    """A host asking for full speed on all wheels every 15 ms (each packet sent `repeat` times in a
    row, for the confirm rule): seconds from its first packet reaching the MCU to all three targets
    at 254, and how many of its loops' packets had reached the MCU by then."""
    emu = _emulator(elf, 1)
    try:
        packet = raw.encode_raw(raw.MODE_SET, (FULL, FULL, FULL)) * repeat
        while emu.now < 1.0:
            emu.host_write(packet)
            emu.advance_to(emu.now + HOST_PERIOD_S)
        log, arrivals = emu.firmware.maestro_log, [t for t, _ in emu.firmware.downlink_log]
        t_full = max(min(t for t, channel, target in log if channel == c and target == FULL) for c in range(3))
        return t_full - arrivals[0], sum(1 for t in arrivals if t <= t_full)
    finally:
        emu.close()


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    try:
        seeds = list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        seeds = []
    if not seeds:
        raise SystemExit(f"--seeds {text}: expected N or N-M with N <= M")
    return seeds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elf", default=str(DEFAULT_ELF), help="the raw image (default %(default)s)")
    parser.add_argument("--seconds", type=float, default=3.0, help="seconds of noise per seed (default 3)")
    parser.add_argument("--seeds", default="1-8", help="seeds N-M (default 1-8)")
    parser.add_argument("--confirm", action="store_true",
                        help="the image was built with KIWI_RAW_CONFIRM=1: the host sends each packet twice")
    args = parser.parse_args(argv)
    if not pathlib.Path(args.elf).is_file():
        print(f"{args.elf} does not exist (build it with `make firmware`)", file=sys.stderr)
        return 1
    if not (math.isfinite(args.seconds) and 0.1 <= args.seconds <= 600):
        print(f"--seconds {args.seconds:g} must be within 0.1-600", file=sys.stderr)
        return 1
    seeds = _seeds(args.seeds)
    print(f"{args.elf}: {args.seconds:g} s of random bytes at 9600 baud per seed")
    print(" seed  motion/s  changes  peak  mean  path_m  net_m  turn_deg")
    rows = []
    for seed in seeds:
        r = noise_run(args.elf, seed, args.seconds)
        rows.append(r)
        print(f" {r['seed']:4d}  {r['motion_per_s']:8.2f}  {r['changes']:7d}  {r['peak']:4d}  {r['mean']:4.1f}  "
              f"{r['path_m']:6.3f}  {r['net_m']:5.3f}  {r['turn_deg']:8.1f}")
    mean = {k: statistics.fmean(r[k] for r in rows) for k in ("motion_per_s", "mean", "path_m", "net_m", "turn_deg")}
    print(f" mean  {mean['motion_per_s']:8.2f}  {'':7}  {max(r['peak'] for r in rows):4d}  {mean['mean']:4.1f}  "
          f"{mean['path_m']:6.3f}  {mean['net_m']:5.3f}  {mean['turn_deg']:8.1f}   "
          f"(path max {max(r['path_m'] for r in rows):.3f} m)")
    ramp_s, loops = host_ramp(args.elf, 2 if args.confirm else 1)
    print(f"host at 15 ms asking 254 on all wheels: full target {1000 * ramp_s:.1f} ms after its first packet "
          f"reached the MCU, with the packet of its loop {loops}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
