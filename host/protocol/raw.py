"""The paper's raw 4-byte packet protocol (Mode, Speed1, Speed2, Speed3) and its reply."""
from __future__ import annotations

import struct
from dataclasses import dataclass

RAW_PACKET_BYTES = 4
RAW_REPLY_BYTES = 19
MODE_REPORT, MODE_SET, MODE_SET_REPORT = 1, 2, 3
_REPLY = "<B6H3h"


def encode_raw(mode: int, targets=(127, 127, 127)) -> bytes:
    values = tuple(int(t) for t in targets)
    if mode not in (1, 2, 3):
        raise ValueError(f"raw mode must be 1, 2 or 3, got {mode}")
    if len(values) != 3 or any(not 0 <= t <= 254 for t in values):
        raise ValueError(f"three servo targets 0-254 expected, got {targets!r}")
    return bytes((mode, *values))


@dataclass(frozen=True)
class RawReply:
    mode: int
    sonar_cm: tuple[int | None, ...]  # None: no echo (0xFFFF) or no reading yet (0)
    wheel_counts_per_s: tuple[int, int, int]

    @classmethod
    def from_bytes(cls, data: bytes) -> RawReply:
        if len(data) != RAW_REPLY_BYTES:
            raise ValueError(f"raw reply is {RAW_REPLY_BYTES} bytes, got {len(data)}")
        v = struct.unpack(_REPLY, data)
        return cls(v[0], tuple(None if d in (0, 0xFFFF) else d for d in v[1:7]), tuple(v[7:10]))

    def to_bytes(self) -> bytes:
        sonar = (0xFFFF if d is None else d for d in self.sonar_cm)
        return struct.pack(_REPLY, self.mode, *sonar, *self.wheel_counts_per_s)


@dataclass
class RawCounters:
    packets_ok: int = 0
    bad_modes: int = 0
    bad_targets: int = 0


class RawPacketDecoder:
    """Assembles raw packets as the firmware does for back-to-back bytes: a byte that is not a
    mode (1-3) where a mode is expected is dropped; a packet with a target of 255 is dropped.
    (The firmware also drops a partial packet after a silence of four byte times.)"""

    def __init__(self):
        self._buf = bytearray()
        self.counters = RawCounters()

    def reset_partial(self):
        self._buf.clear()

    def feed(self, data: bytes) -> list[bytes]:
        packets = []
        for byte in data:
            if not self._buf and byte not in (1, 2, 3):
                self.counters.bad_modes += 1
                continue
            self._buf.append(byte)
            if len(self._buf) < RAW_PACKET_BYTES:
                continue
            packet, self._buf = bytes(self._buf), bytearray()
            if any(t > 254 for t in packet[1:]):
                self.counters.bad_targets += 1
                continue
            self.counters.packets_ok += 1
            packets.append(packet)
        return packets
