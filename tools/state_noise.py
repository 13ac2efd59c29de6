"""Random bytes interleaved with a genuine STATE stream: what the noise forges and what reaches the host.

Prints how many CRC-valid STATE frames the noise makes, how many the host rejected as implausible
(host/timeline.py, docs/protocol.md), and how far the host's MCU clock and encoder counts end from
those of the clean stream. Usage: python tools/state_noise.py [MEGABYTES] [SEED]
"""
from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from host.link import Link, Sample  # noqa: E402
from host.protocol import frames as fr  # noqa: E402
from host.protocol import messages as msg  # noqa: E402
from host.robot import load_robot  # noqa: E402
from host.timeline import TICK_S  # noqa: E402

ROBOT = load_robot()
PERIOD_S = ROBOT.link.telemetry_period_s
CHUNK = 2048  # noise bytes between two genuine frames


class Stream:
    """A port that hands over the prepared chunks, one per read, a period of host time apart."""

    def __init__(self, chunks):
        self.chunks, self.t, self.name = chunks, 0.0, "noise"

    def clock(self):
        return self.t

    @property
    def in_waiting(self):
        return len(self.chunks[-1]) if self.chunks else 0

    def read(self, n=1):
        self.t += PERIOD_S
        return self.chunks.pop() if self.chunks else b""

    def write(self, data):
        return len(data)


def genuine(n):
    identify = fr.encode_frame(fr.Type.IDENTIFY, 0, msg.Identify(
        (1, 1, 0), fr.PROTOCOL_VERSION, 0, round(PERIOD_S * 1000), 250, ROBOT.link.baud, (0,), (30, 270, 150),
        1, 30, 5).to_payload())
    period_ticks = PERIOD_S / TICK_S
    # Three wheels below their top speed (3.4 counts a period), counts wrapping as the MCU's do.
    frames = [fr.encode_frame(fr.Type.STATE, i, msg.State(
        round(i * period_ticks) & 0xFFFF, 0, 0, (3 * i, -2 * i, i),
        msg.SonarReading(None, None, False, 0)).to_payload()) for i in range(n)]
    return identify, frames


def run(chunks):
    port = Stream(list(reversed(chunks)))
    link = Link(port, "noise", ROBOT)
    last = None
    while port.chunks:
        for event in link.poll():
            if isinstance(event, Sample):
                last = event
    return link, last


def main() -> None:
    megabytes = float(sys.argv[1]) if len(sys.argv) > 1 else 4.0
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 1)
    n = max(2, int(megabytes * 1e6 / CHUNK))
    identify, frames = genuine(n)
    clean_link, clean = run([identify, *frames])
    noisy = [identify]
    for frame in frames:
        noisy += [frame, rng.randbytes(CHUNK)]
    link, last = run(noisy)
    summary = link.summary()
    forged = link.decoder.counters.frames_ok - clean_link.decoder.counters.frames_ok
    print(f"{n * CHUNK / 1e6:.1f} MB of random bytes between {n} genuine STATE frames: "
          f"{forged} CRC-valid frames forged (any type), {summary['rejected_states']} STATE frames rejected "
          f"(time {summary['rejected_by_time']}, counts {summary['rejected_by_counts']}, "
          f"ack {summary['rejected_by_ack']}), {summary['resyncs']} resyncs")
    print(f"accepted STATE frames: {summary['states']} of {clean_link.summary()['states']} genuine; "
          f"clock off by {abs(last.t_mcu_s - clean.t_mcu_s) * 1000:.3f} ms, counts off by "
          f"{max(abs(a - b) for a, b in zip(last.counts, clean.counts))}; lost_states {summary['lost_states']}")


if __name__ == "__main__":
    main()
