"""Frame layer of the link protocol: CRCs, frame encoding and the resynchronising decoder.

Byte-exact with firmware/src/protocol.cpp; both are checked against tests/vectors/protocol.txt.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

SYNC = 0xA5
PROTOCOL_VERSION = 2  # 2: SONAR_ORDER
DOWNLINK = "down"  # host -> MCU
UPLINK = "up"  # MCU -> host


class Type(enum.IntEnum):
    STATE = 0x1
    SET = 0x2
    SET_REPORT = 0x3
    REPORT = 0x4
    STOP = 0x5
    IDENTIFY = 0x6
    STATS = 0x7
    SET_PERIOD = 0x8
    SONAR_ORDER = 0x9


STATE_PAYLOAD = 11
IDENTIFY_PAYLOAD = 27
STATS_PAYLOAD = 24
SONAR_ORDER_PAYLOAD = 4
MAX_FRAME = 2 + 27 + 2

_PAYLOAD = {
    UPLINK: {Type.STATE: STATE_PAYLOAD, Type.IDENTIFY: IDENTIFY_PAYLOAD, Type.STATS: STATS_PAYLOAD},
    DOWNLINK: {
        Type.SET: 3, Type.SET_REPORT: 3, Type.REPORT: 0, Type.STOP: 0,
        Type.IDENTIFY: 0, Type.STATS: 0, Type.SET_PERIOD: 1, Type.SONAR_ORDER: SONAR_ORDER_PAYLOAD,
    },
}
CRC8_TYPES = frozenset({Type.STATE})


def _table8():
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


def _table16():
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
        table.append(crc)
    return tuple(table)


_CRC8 = _table8()
_CRC16 = _table16()


def crc8(data: bytes, crc: int = 0) -> int:
    """CRC-8/SMBUS (poly 0x07, init 0): the STATE frame's check."""
    for byte in data:
        crc = _CRC8[crc ^ byte]
    return crc


def crc16(data: bytes, crc: int = 0) -> int:
    """CRC-16/XMODEM (poly 0x1021, init 0): every other frame's check."""
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ _CRC16[(crc >> 8) ^ byte]
    return crc


def payload_length(direction: str, type_: int) -> int | None:
    """Payload length of a type on a direction, or None when the type is not valid there."""
    return _PAYLOAD[direction].get(type_)


def crc_length(type_: int) -> int:
    return 1 if type_ in CRC8_TYPES else 2


def frame_length(direction: str, type_: int) -> int:
    return 2 + _PAYLOAD[direction][type_] + crc_length(type_)


def encode_frame(type_: int, seq: int, payload: bytes = b"") -> bytes:
    """One whole frame: sync, header (type << 4 | seq & 15), payload, CRC little-endian."""
    covered = bytes(((type_ << 4) | (seq & 0x0F),)) + bytes(payload)
    if type_ in CRC8_TYPES:
        check = bytes((crc8(covered),))
    else:
        value = crc16(covered)
        check = bytes((value & 0xFF, value >> 8))
    return bytes((SYNC,)) + covered + check


@dataclass(frozen=True)
class Frame:
    type: int
    seq: int
    payload: bytes


@dataclass
class DecoderCounters:
    frames_ok: int = 0
    crc_errors: int = 0
    bad_headers: int = 0
    junk_bytes: int = 0
    lost_frames: int = 0  # gaps in the sequence numbers of accepted frames


class FrameDecoder:
    """Streaming decoder: feed bytes, get frames. Never raises on any input.

    Same algorithm as the firmware's FrameParser: a candidate that fails its header or CRC
    check gives up only its sync byte and the buffered bytes are scanned again, so the
    decoder is back in step by the next whole frame.
    """

    def __init__(self, direction: str = UPLINK):
        if direction not in _PAYLOAD:
            raise ValueError(f"direction must be {UPLINK!r} or {DOWNLINK!r}, not {direction!r}")
        self._lengths = _PAYLOAD[direction]
        self._buf = bytearray()
        self._last_seq: int | None = None
        self.counters = DecoderCounters()

    @property
    def pending(self) -> int:
        return len(self._buf)

    def feed(self, data: bytes) -> list[Frame]:
        self._buf += data
        frames = []
        while True:
            frame = self._take()
            if frame is None:
                return frames
            frames.append(frame)

    def _drop_one(self):
        del self._buf[0]
        self.counters.junk_bytes += 1

    def _take(self) -> Frame | None:
        buf = self._buf
        while buf:
            if buf[0] != SYNC:
                index = buf.find(SYNC)
                drop = len(buf) if index < 0 else index
                del buf[:drop]
                self.counters.junk_bytes += drop
                continue
            if len(buf) < 2:
                return None
            type_ = buf[1] >> 4
            length = self._lengths.get(type_)
            if length is None:
                self.counters.bad_headers += 1
                self._drop_one()
                continue
            crc_len = crc_length(type_)
            need = 2 + length + crc_len
            if len(buf) < need:
                return None
            covered = bytes(buf[1:2 + length])
            if crc_len == 1:
                ok = crc8(covered) == buf[2 + length]
            else:
                ok = crc16(covered) == buf[2 + length] | (buf[3 + length] << 8)
            if not ok:
                self.counters.crc_errors += 1
                self._drop_one()
                continue
            seq = buf[1] & 0x0F
            del buf[:need]
            self.counters.frames_ok += 1
            if self._last_seq is not None:
                self.counters.lost_frames += (seq - self._last_seq - 1) & 0x0F
            self._last_seq = seq
            return Frame(type_, seq, covered[1:])
        return None
