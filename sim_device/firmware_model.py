"""The firmware's behaviour in Python: framed protocol, MCU-timed telemetry, sonar schedule, safety stop.

Mirrors firmware/src/framed_link.cpp and robot_io.cpp event by event on a virtual clock; the
frame layer is the host's codec (the same bytes the firmware's parser is tested against).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from host.protocol import frames as fr
from host.protocol import messages as msg

TX_RING_BYTES = 63  # Arduino core: 64-byte ring, 63 usable (hardware.md)
RESET_POWER_ON = 0x01


@dataclass(frozen=True)
class FirmwareParams:
    """The firmware's build settings (firmware/include/kiwi_config.h)."""
    baud: int = 9600
    telemetry_period_ms: int = 15
    command_timeout_s: float = 0.25
    sonar_spacing_s: float = 0.030
    sonar_trigger_us: int = 5
    sonar_temperature_c: int = 20
    sonar_holdoff_s: float = 750e-6
    sonar_no_echo_us: int = 18500
    sonar_angles_deg: tuple = (0, 60, 120, 180, 240, 300)
    wheel_angles_deg: tuple = (30, 270, 150)
    firmware_version: tuple = (1, 1, 0)
    build_id: int = 0

    @property
    def min_period_ms(self) -> int:
        frame_us = fr.frame_length(fr.UPLINK, fr.Type.STATE) * 10 * 1_000_000 // self.baud
        return (frame_us + 999) // 1000


def echo_to_cm(width_us: int, temperature_c: int) -> int:
    """firmware/src/sonar.cpp sonar_echo_to_cm, integer for integer."""
    if width_us >= 18500:
        return msg.SONAR_NO_ECHO
    c_dm_per_s = 3315 + 6 * temperature_c
    cm = (width_us * c_dm_per_s + 100000) // 200000
    if cm > 300:
        return msg.SONAR_NO_ECHO
    return max(cm, 2)


@dataclass
class _Ping:
    sensor: int
    done_at: float
    word_cm: int


@dataclass
class FirmwareStats:
    bad_commands: int = 0
    lost_commands: int = 0
    tx_skipped: int = 0
    timeout_stops: int = 0
    sonar_no_echo: int = 0
    errors_at_stats: int = 0
    skipped_at_stats: int = 0


class FirmwareModel:
    """`receive(now, data)` takes downlink bytes; `service(now)` runs what is due and sends uplink
    bytes through `send(now, data)`; `next_event(now)` says when something is due next.
    `sonar_range_m(sensor)` (None = no echo) and `encoder_counts()` connect it to the physics."""

    def __init__(self, params: FirmwareParams, send: Callable[[float, bytes], None],
                 tx_backlog: Callable[[float], int], sonar_range_m: Callable[[int], float | None],
                 encoder_counts: Callable[[], tuple[int, int, int]], reset_cause: int = RESET_POWER_ON):
        self.params = params
        self._send, self._tx_backlog = send, tx_backlog
        self._sonar_range_m, self._encoder_counts = sonar_range_m, encoder_counts
        self.reset_cause = reset_cause
        self.parser = fr.FrameDecoder(fr.DOWNLINK)
        self.stats = FirmwareStats()
        self.targets = (msg.NEUTRAL_TARGET,) * 3
        self.period_ms = params.telemetry_period_ms
        self._next_tick = self.period_ms / 1000.0
        self._up_seq = 0
        self._ack_seq = 0
        self._seen_command = False
        self._armed = False
        self._last_motion = 0.0
        self._want_state = self._want_identify = self._want_stats = False
        self._ping: _Ping | None = None
        self._last_trigger: float | None = None
        self._next_ping_at = 0.0
        self._sonar_order = msg.all_round_order(len(params.sonar_angles_deg))
        self._sonar_slot = 0
        self._sonar_counter = 0
        self._sonar_word = msg.SONAR_NO_SENSOR << 9

    @property
    def holding(self) -> bool:
        return not self._armed

    @property
    def sonar_order(self) -> tuple[int, ...]:
        """The sensors pinged in turn (SONAR_ORDER; at boot all of them)."""
        return self._sonar_order

    # ---- downlink ------------------------------------------------------------------------
    def receive(self, now: float, data: bytes) -> None:
        for frame in self.parser.feed(data):
            self._dispatch(now, frame)

    def _dispatch(self, now: float, frame: fr.Frame) -> None:
        t, p = frame.type, frame.payload
        if t in (fr.Type.SET, fr.Type.SET_REPORT) and any(b > msg.MAX_TARGET for b in p):
            self.stats.bad_commands += 1
            return
        if t == fr.Type.SET_PERIOD and p[0] != 0 and p[0] < self.params.min_period_ms:
            self.stats.bad_commands += 1
            return
        order = None
        if t == fr.Type.SONAR_ORDER:
            order = msg.decode_sonar_order(p, len(self.params.sonar_angles_deg))
            if order is None:
                self.stats.bad_commands += 1
                return
        if self._seen_command:
            self.stats.lost_commands += (frame.seq - self._ack_seq - 1) & 0x0F
        self._seen_command = True
        self._ack_seq = frame.seq
        if t in (fr.Type.SET, fr.Type.SET_REPORT):
            self.targets = tuple(p)
            self._armed, self._last_motion = True, now
            if t == fr.Type.SET_REPORT and self.period_ms == 0:
                self._want_state = True
        elif t == fr.Type.REPORT:
            self._want_state = self._want_state or self.period_ms == 0
        elif t == fr.Type.STOP:
            self.targets, self._armed = (msg.NEUTRAL_TARGET,) * 3, False
        elif t == fr.Type.IDENTIFY:
            self._want_identify = True
        elif t == fr.Type.STATS:
            self._want_stats = True
        elif t == fr.Type.SET_PERIOD:
            self.period_ms = p[0]
            self._next_tick = now + self.period_ms / 1000.0
        elif t == fr.Type.SONAR_ORDER and order != self._sonar_order:  # a repeated order goes on
            self._sonar_order, self._sonar_slot = order, 0

    # ---- what is due ---------------------------------------------------------------------
    def next_event(self, now: float) -> float:
        # A ping's completion needs no event of its own: its reading was taken when it started,
        # and service() books it before anything that could report it.
        ping = self._ping
        times = [self._next_ping_at if ping is None else
                 max(self._last_trigger + self.params.sonar_spacing_s, ping.done_at + 200e-6)]
        if self.period_ms:
            times.append(self._next_tick)
        if self._armed:
            times.append(self._last_motion + self.params.command_timeout_s)
        if self._want_identify or self._want_stats:
            times.append(now + 10.0 / self.params.baud)  # a reply waits for TX room: one byte time
        return max(now, min(times))

    def service(self, now: float) -> None:
        if self._armed and now - self._last_motion >= self.params.command_timeout_s - 1e-12:
            self._armed = False
            self.targets = (msg.NEUTRAL_TARGET,) * 3
            self.stats.timeout_stops += 1
        self._service_sonar(now)
        if self.period_ms and now >= self._next_tick - 1e-12:
            self._send_state(now)
            period = self.period_ms / 1000.0
            self._next_tick += period
            if now >= self._next_tick:
                self._next_tick = now + period
        if self._want_state:
            self._send_state(now)
            self._want_state = False
        if self._want_identify and self._room(now) >= fr.frame_length(fr.UPLINK, fr.Type.IDENTIFY):
            self._frame(now, fr.Type.IDENTIFY, self._identify().to_payload())
            self._want_identify = False
        if self._want_stats and self._room(now) >= fr.frame_length(fr.UPLINK, fr.Type.STATS):
            self._frame(now, fr.Type.STATS, self._stats_payload())
            self._want_stats = False

    def _service_sonar(self, now: float) -> None:
        if self._ping is not None and now >= self._ping.done_at - 1e-12:
            ping = self._ping
            if ping.word_cm == msg.SONAR_NO_ECHO:
                self.stats.sonar_no_echo += 1
            self._sonar_counter = (self._sonar_counter + 1) & 0x0F
            self._sonar_word = ping.word_cm | (ping.sensor << 9) | (self._sonar_counter << 12)
            self._next_ping_at = max(self._last_trigger + self.params.sonar_spacing_s, ping.done_at + 200e-6)
            self._ping = None
        if self._ping is None and now >= self._next_ping_at - 1e-12:
            self._start_ping(now)

    def _start_ping(self, now: float) -> None:
        p = self.params
        sensor = self._sonar_order[self._sonar_slot]
        self._sonar_slot = (self._sonar_slot + 1) % len(self._sonar_order)
        self._last_trigger = now
        rise = now + p.sonar_trigger_us * 1e-6 + p.sonar_holdoff_s
        distance_m = self._sonar_range_m(sensor)
        if distance_m is None:
            self._ping = _Ping(sensor, rise + p.sonar_no_echo_us * 1e-6, msg.SONAR_NO_ECHO)
            return
        c_m_s = 331.5 + 0.6 * p.sonar_temperature_c
        width_us = int(2.0 * distance_m / c_m_s * 1e6)
        self._ping = _Ping(sensor, rise + min(width_us, p.sonar_no_echo_us) * 1e-6,
                           echo_to_cm(width_us, p.sonar_temperature_c))

    # ---- uplink --------------------------------------------------------------------------
    def _room(self, now: float) -> int:
        return TX_RING_BYTES - self._tx_backlog(now)

    def _frame(self, now: float, type_: int, payload: bytes) -> bool:
        if self._room(now) < 2 + len(payload) + fr.crc_length(type_):
            return False
        self._send(now, fr.encode_frame(type_, self._up_seq, payload))
        self._up_seq = (self._up_seq + 1) & 0x0F
        return True

    def _flags(self) -> int:
        flags = msg.FLAG_HOLDING if self.holding else 0
        if self._error_total() != self.stats.errors_at_stats:
            flags |= msg.FLAG_LINK_ERROR
        if self.stats.tx_skipped != self.stats.skipped_at_stats:
            flags |= msg.FLAG_TX_SKIPPED
        return flags

    def _error_total(self) -> int:
        c = self.parser.counters
        return c.crc_errors + c.bad_headers + self.stats.bad_commands

    def _send_state(self, now: float) -> None:
        ticks = (int(now * 1e6) >> 6) & 0xFFFF
        counts = tuple(((c + 0x8000) & 0xFFFF) - 0x8000 for c in self._encoder_counts())
        payload = (ticks.to_bytes(2, "little") + bytes(((self._flags() | self._ack_seq) & 0xFF,))
                   + b"".join(c.to_bytes(2, "little", signed=True) for c in counts)
                   + self._sonar_word.to_bytes(2, "little"))
        if not self._frame(now, fr.Type.STATE, payload):
            self.stats.tx_skipped += 1

    def _identify(self) -> msg.Identify:
        p = self.params
        return msg.Identify(p.firmware_version, fr.PROTOCOL_VERSION, p.build_id, self.period_ms,
                            round(p.command_timeout_s * 1000), p.baud, tuple(p.sonar_angles_deg),
                            tuple(p.wheel_angles_deg), self.reset_cause, round(p.sonar_spacing_s * 1000),
                            p.sonar_trigger_us)

    def _stats_payload(self) -> bytes:
        c, s = self.parser.counters, self.stats
        values = dict(frames_ok=c.frames_ok, crc_errors=c.crc_errors, bad_headers=c.bad_headers,
                      junk_bytes=c.junk_bytes, bad_commands=s.bad_commands, lost_commands=s.lost_commands,
                      timeout_stops=s.timeout_stops, sonar_no_echo=s.sonar_no_echo, tx_skipped=s.tx_skipped)
        s.errors_at_stats, s.skipped_at_stats = self._error_total(), s.tx_skipped
        return msg.encode_stats_payload({k: v & 0xFFFF for k, v in values.items()})
