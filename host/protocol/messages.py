"""Payloads of the link protocol: commands the host sends and the MCU's STATE, IDENTIFY, STATS."""
from __future__ import annotations

import operator
import struct
from dataclasses import dataclass

from host.protocol.frames import (IDENTIFY_PAYLOAD, SONAR_ORDER_PAYLOAD, STATE_PAYLOAD, STATS_PAYLOAD, Type,
                                  encode_frame)

NEUTRAL_TARGET = 127
MAX_TARGET = 254
SONAR_NO_ECHO = 0x1FF
SONAR_NO_READING = 0
SONAR_NO_SENSOR = 7
SONAR_ORDER_SLOTS = 8  # a SONAR_ORDER names up to this many pings, repeated
SONAR_ORDER_END = 0xF
TIME_UNIT_US = 64  # STATE timestamps count micros() >> 6
TIME_WRAP_TICKS = 1 << 16

FLAG_HOLDING = 0x10
FLAG_LINK_ERROR = 0x20
FLAG_ENCODER_ERROR = 0x40
FLAG_TX_SKIPPED = 0x80


def _targets(targets) -> bytes:
    values = tuple(int(t) for t in targets)
    if len(values) != 3 or any(not 0 <= t <= MAX_TARGET for t in values):
        raise ValueError(f"three servo targets 0-{MAX_TARGET} expected, got {targets!r}")
    return bytes(values)


def encode_set(seq: int, targets, report: bool = False) -> bytes:
    """Paper mode 2 (report=False) or mode 3 (report=True)."""
    return encode_frame(Type.SET_REPORT if report else Type.SET, seq, _targets(targets))


def encode_report(seq: int) -> bytes:
    """Paper mode 1: report, change nothing."""
    return encode_frame(Type.REPORT, seq)


def encode_stop(seq: int) -> bytes:
    return encode_frame(Type.STOP, seq)


def encode_identify(seq: int) -> bytes:
    return encode_frame(Type.IDENTIFY, seq)


def encode_stats(seq: int) -> bytes:
    return encode_frame(Type.STATS, seq)


def encode_set_period(seq: int, period_ms: int) -> bytes:
    if not 0 <= period_ms <= 255:
        raise ValueError(f"telemetry period must be 0-255 ms, got {period_ms}")
    return encode_frame(Type.SET_PERIOD, seq, bytes((period_ms,)))


def sonar_order_payload(order) -> bytes:
    """The sensors to ping in turn (1-8 indices 0-14) as eight nibbles, low nibble first, 0xF after the last."""
    slots = [operator.index(s) for s in order]  # integers only: 1.7 is no sensor
    if not 1 <= len(slots) <= SONAR_ORDER_SLOTS or any(not 0 <= s < SONAR_ORDER_END for s in slots):
        raise ValueError(f"a sonar order is 1-{SONAR_ORDER_SLOTS} sensor indices 0-14, got {order!r}")
    slots += [SONAR_ORDER_END] * (SONAR_ORDER_SLOTS - len(slots))
    return bytes(slots[i] | (slots[i + 1] << 4) for i in range(0, SONAR_ORDER_SLOTS, 2))


def decode_sonar_order(payload: bytes, sensors: int) -> tuple[int, ...] | None:
    """firmware/src/sonar.cpp decode_sonar_order: the order, or None when the MCU refuses it
    (empty, a sensor it does not have, a sensor after the end)."""
    if len(payload) != SONAR_ORDER_PAYLOAD:
        return None
    nibbles = [(payload[i // 2] >> (4 * (i % 2))) & 0xF for i in range(SONAR_ORDER_SLOTS)]
    n = nibbles.index(SONAR_ORDER_END) if SONAR_ORDER_END in nibbles else SONAR_ORDER_SLOTS
    order, rest = nibbles[:n], nibbles[n:]
    if not order or any(s >= sensors for s in order) or any(s != SONAR_ORDER_END for s in rest):
        return None
    return tuple(order)


def all_round_order(sensors: int) -> tuple[int, ...]:
    """Every sensor in index order (as many as an order holds): the MCU's order at boot."""
    return tuple(range(min(sensors, SONAR_ORDER_SLOTS)))


def encode_sonar_order(seq: int, order) -> bytes:
    return encode_frame(Type.SONAR_ORDER, seq, sonar_order_payload(order))


@dataclass(frozen=True)
class SonarReading:
    sensor: int | None  # 0-5, None before the first reading
    distance_cm: int | None  # 2-300, None for no echo or no reading yet
    no_echo: bool
    counter: int  # 0-15, advances once per completed ping

    @classmethod
    def from_word(cls, word: int) -> SonarReading:
        cm = word & 0x1FF
        sensor = (word >> 9) & 0x7
        counter = word >> 12
        if sensor == SONAR_NO_SENSOR:
            return cls(None, None, False, counter)
        no_echo = cm == SONAR_NO_ECHO
        return cls(sensor, None if no_echo or cm == SONAR_NO_READING else cm, no_echo, counter)

    def to_word(self) -> int:
        if self.sensor is None:
            return (SONAR_NO_SENSOR << 9) | (self.counter << 12)
        cm = SONAR_NO_ECHO if self.no_echo else (self.distance_cm or 0)
        return cm | (self.sensor << 9) | ((self.counter & 0x0F) << 12)


@dataclass(frozen=True)
class State:
    time_ticks: int  # MCU micros() >> 6, modulo 2**16
    ack_seq: int  # sequence number of the last command applied
    flags: int
    encoder_counts: tuple[int, int, int]  # cumulative, modulo 2**16 (signed view)
    sonar: SonarReading

    @property
    def holding(self) -> bool:
        return bool(self.flags & FLAG_HOLDING)

    def to_payload(self) -> bytes:
        return struct.pack(
            "<HB3hH", self.time_ticks & 0xFFFF, (self.flags & 0xF0) | (self.ack_seq & 0x0F),
            *(((c + 0x8000) & 0xFFFF) - 0x8000 for c in self.encoder_counts), self.sonar.to_word(),
        )

    @classmethod
    def from_payload(cls, payload: bytes) -> State:
        if len(payload) != STATE_PAYLOAD:
            raise ValueError(f"STATE payload is {STATE_PAYLOAD} bytes, got {len(payload)}")
        ticks, ack, e1, e2, e3, word = struct.unpack("<HB3hH", payload)
        return cls(ticks, ack & 0x0F, ack & 0xF0, (e1, e2, e3), SonarReading.from_word(word))


@dataclass(frozen=True)
class Identify:
    firmware_version: tuple[int, int, int]
    protocol_version: int
    build_id: int
    telemetry_period_ms: int
    command_timeout_ms: int
    link_baud: int
    sonar_angles_deg: tuple[int, ...]
    wheel_angles_deg: tuple[int, ...]
    reset_cause: int
    sonar_spacing_ms: int
    sonar_trigger_us: int

    _FORMAT = "<3BBIBHHB6BB3BBBB"

    def to_payload(self) -> bytes:
        sonar = list(a // 2 for a in self.sonar_angles_deg) + [0xFF] * (6 - len(self.sonar_angles_deg))
        wheels = list(a // 2 for a in self.wheel_angles_deg) + [0xFF] * (3 - len(self.wheel_angles_deg))
        return struct.pack(
            self._FORMAT, *self.firmware_version, self.protocol_version, self.build_id,
            self.telemetry_period_ms, self.command_timeout_ms, self.link_baud // 100,
            len(self.sonar_angles_deg), *sonar, len(self.wheel_angles_deg), *wheels,
            self.reset_cause, self.sonar_spacing_ms, self.sonar_trigger_us,
        )

    @classmethod
    def from_payload(cls, payload: bytes) -> Identify:
        if len(payload) != IDENTIFY_PAYLOAD:
            raise ValueError(f"IDENTIFY payload is {IDENTIFY_PAYLOAD} bytes, got {len(payload)}")
        v = struct.unpack(cls._FORMAT, payload)
        n_sonar, n_wheel = min(v[8], 6), min(v[15], 3)
        return cls(
            firmware_version=tuple(v[0:3]), protocol_version=v[3], build_id=v[4],
            telemetry_period_ms=v[5], command_timeout_ms=v[6], link_baud=v[7] * 100,
            sonar_angles_deg=tuple(2 * a for a in v[9:9 + n_sonar]),
            wheel_angles_deg=tuple(2 * a for a in v[16:16 + n_wheel]),
            reset_cause=v[19], sonar_spacing_ms=v[20], sonar_trigger_us=v[21],
        )

    def reset_cause_names(self) -> list[str]:
        """ATmega2560 MCUSR bits (datasheet section 12.5.1)."""
        names = {0x01: "power-on", 0x02: "external", 0x04: "brown-out", 0x08: "watchdog", 0x10: "jtag"}
        return [name for bit, name in names.items() if self.reset_cause & bit] or ["unknown"]


STATS_FIELDS = (
    "frames_ok", "crc_errors", "bad_headers", "junk_bytes", "bad_commands", "lost_commands",
    "timeout_stops", "encoder_illegal_1", "encoder_illegal_2", "encoder_illegal_3",
    "sonar_no_echo", "tx_skipped",
)


def decode_stats(payload: bytes) -> dict[str, int]:
    if len(payload) != STATS_PAYLOAD:
        raise ValueError(f"STATS payload is {STATS_PAYLOAD} bytes, got {len(payload)}")
    return dict(zip(STATS_FIELDS, struct.unpack("<12H", payload)))


def encode_stats_payload(values: dict[str, int]) -> bytes:
    return struct.pack("<12H", *(min(int(values.get(name, 0)), 0xFFFF) for name in STATS_FIELDS))
