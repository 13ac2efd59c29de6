"""The host's end of the serial link: pyserial port, identify handshake, checked telemetry, statistics."""
from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field

import serial

from host.protocol import frames as fr
from host.protocol import messages as msg
from host.timeline import TICK_S, StateLimits, Timeline


class LinkError(Exception):
    """A problem with the link, in one line that names the port."""


@dataclass(frozen=True)
class Sample:
    """One STATE frame, unwrapped into what the host uses: MCU time t_mcu_s of the sample,
    cumulative counts, the latest sonar reading in metres (converted here, once)."""
    t_mcu_s: float
    t_host_s: float
    counts: tuple[int, int, int]
    ack_seq: int
    flags: int
    sonar_sensor: int | None  # the sensor of the latest reading, None before the first
    sonar_m: float | None  # its distance; None for no echo, or no reading yet
    new_sonar: bool  # the reading is of a ping completed since the sample before

    @property
    def holding(self) -> bool:
        return bool(self.flags & msg.FLAG_HOLDING)


@dataclass
class LinkStats:
    timeline: Timeline  # lost, rejected and resynced STATE frames (host/timeline.py)
    bytes_in: int = 0
    bytes_out: int = 0
    frames_in: int = 0
    frames_out: int = 0
    states: int = 0  # accepted STATE frames
    latencies_s: deque = field(default_factory=lambda: deque(maxlen=2000))

    @property
    def lost_states(self) -> int:
        """From MCU timestamps: STATE frames that never arrived."""
        return self.timeline.lost_states

    @property
    def rejected_states(self) -> int:
        """CRC-valid STATE frames refused as implausible: they reached nothing."""
        return sum(self.timeline.rejected.values())

    def summary(self, decoder: fr.FrameDecoder) -> dict:
        c, rejected = decoder.counters, self.timeline.rejected
        lat = sorted(self.latencies_s)
        pick = (lambda q: round(lat[min(len(lat) - 1, int(q * len(lat)))] * 1000, 2)) if lat else (lambda q: None)
        resync = dict(last_resync=self.timeline.last_resync) if self.timeline.resyncs else {}
        return dict(bytes_in=self.bytes_in, bytes_out=self.bytes_out, frames_in=self.frames_in,
                    frames_out=self.frames_out, states=self.states, lost_states=self.lost_states,
                    rejected_states=self.rejected_states,
                    **{f"rejected_by_{reason}": rejected[reason] for reason in ("time", "counts", "ack")},
                    resyncs=self.timeline.resyncs, **resync, lost_frames_by_seq=c.lost_frames, crc_errors=c.crc_errors,
                    bad_headers=c.bad_headers, junk_bytes=c.junk_bytes, ack_latency_ms_p50=pick(0.5),
                    ack_latency_ms_p95=pick(0.95))


class Link:
    """Owns a pyserial-like port. In lockstep emulation the port carries a virtual clock
    (`port.clock`), and every timeout here runs on it; otherwise on time.monotonic."""

    def __init__(self, port, name: str | None = None, robot=None):
        """robot: the description whose wheels' top speed bounds the encoder steps (default config/robot.toml)."""
        self.port = port
        self.name = name or getattr(port, "name", None) or getattr(port, "port", "?")
        self.clock = getattr(port, "clock", time.monotonic)
        self.decoder = fr.FrameDecoder(fr.UPLINK)
        if robot is None:
            from host.robot import load_robot

            robot = load_robot()
        # The period is the MCU's own, from IDENTIFY (builds differ: 15 ms, 10 ms at 115200 baud);
        # until it is known a STATE may take any forward step within the gap.
        self.timeline = Timeline(StateLimits.for_robot(robot, None))
        self.stats = LinkStats(self.timeline)
        self.identify: msg.Identify | None = None
        self._seq = 1  # the MCU acknowledges 0 before any command: start elsewhere to see the change
        self._sent_at: dict[int, float] = {}
        self._last_ack: int | None = None
        self._unacked: list[int] = []  # sequence numbers sent and not yet echoed, oldest first
        self._sonar_counter: int | None = None
        self._pending: deque = deque(maxlen=512)  # events not yet asked for

    @classmethod
    def open(cls, url: str, baud: int = 9600, robot=None) -> Link:
        try:
            port = serial.serial_for_url(url, baudrate=baud, timeout=0.05, write_timeout=1.0)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise LinkError(f"cannot open port {url}: {exc}") from None
        return cls(port, url, robot)

    def close(self) -> None:
        try:
            self.port.close()
        except (serial.SerialException, OSError):
            pass

    # ---- sending -------------------------------------------------------------------------
    def _write(self, frame_bytes: bytes) -> int:
        seq = self._seq
        self._seq = (self._seq + 1) & 0x0F
        try:
            self.port.write(frame_bytes)
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"write to {self.name} failed: {exc}") from None
        self._sent_at[seq] = self.clock()
        if seq in self._unacked:
            self._unacked.remove(seq)
        self._unacked.append(seq)
        self.stats.bytes_out += len(frame_bytes)
        self.stats.frames_out += 1
        return seq

    def send_targets(self, targets, report: bool = False) -> int:
        return self._write(msg.encode_set(self._seq, targets, report))

    def stop(self) -> int:
        return self._write(msg.encode_stop(self._seq))

    def request_stats(self) -> int:
        return self._write(msg.encode_stats(self._seq))

    def set_period(self, period_ms: int) -> int:
        seq = self._write(msg.encode_set_period(self._seq, period_ms))
        self.timeline.set_period(period_ms / 1000.0 if period_ms else None)
        return seq

    def set_sonar_order(self, order) -> int:
        return self._write(msg.encode_sonar_order(self._seq, order))

    # ---- receiving -----------------------------------------------------------------------
    def poll(self) -> list:
        """Reads what the port has; returns Samples, Identify and stats dicts in arrival order."""
        try:
            waiting = self.port.in_waiting
            data = self.port.read(max(1, waiting))
        except (serial.SerialException, OSError) as exc:
            raise LinkError(f"read from {self.name} failed: {exc}") from None
        if not data:
            return []
        now = self.clock()
        self.stats.bytes_in += len(data)
        events = []
        for frame in self.decoder.feed(data):
            self.stats.frames_in += 1
            try:
                event = self._event(frame, now)
            except ValueError:
                continue
            if event is not None:
                events.append(event)
        return events

    def _event(self, frame: fr.Frame, now: float):
        if frame.type == fr.Type.IDENTIFY:
            self.identify = msg.Identify.from_payload(frame.payload)
            period_ms = self.identify.telemetry_period_ms
            if self.timeline.limits.period_s != (period_ms / 1000.0 if period_ms else None):
                self.timeline.set_period(period_ms / 1000.0 if period_ms else None)
            return self.identify
        if frame.type == fr.Type.STATS:
            return msg.decode_stats(frame.payload)
        return self._sample(msg.State.from_payload(frame.payload), now)

    def _ack_plausible(self, ack: int) -> bool:
        """The MCU echoes the last command it applied: the one echoed before, or one sent since."""
        return self._last_ack is None or ack == self._last_ack or ack in self._unacked

    def _sample(self, state: msg.State, now: float) -> Sample | None:
        """The frame as a Sample, or None when the timeline rejects it (then it touches nothing)."""
        point = self.timeline.accept(state, now, self._ack_plausible(state.ack_seq))
        if point is None:
            return None
        self.stats.states += 1
        if state.ack_seq in self._unacked:
            del self._unacked[:self._unacked.index(state.ack_seq) + 1]
        if self._last_ack is not None and state.ack_seq != self._last_ack and state.ack_seq in self._sent_at:
            self.stats.latencies_s.append(now - self._sent_at.pop(state.ack_seq))
        self._last_ack = state.ack_seq
        new_sonar = state.sonar.sensor is not None and state.sonar.counter != self._sonar_counter
        self._sonar_counter = state.sonar.counter
        cm = state.sonar.distance_cm
        return Sample(point.ticks * TICK_S, now, point.counts, state.ack_seq, state.flags,
                      state.sonar.sensor, None if cm is None else cm / 100.0, new_sonar)

    def wait_for(self, kind, timeout_s: float):
        """The oldest unread event of a type (Sample, msg.Identify or dict), or None after timeout_s."""
        deadline = self.clock() + timeout_s
        while True:
            for i, event in enumerate(self._pending):
                if isinstance(event, kind):
                    del self._pending[i]
                    return event
            self._pending.extend(self.poll())
            if self.clock() >= deadline and not any(isinstance(e, kind) for e in self._pending):
                return None

    def next_sample(self, timeout_s: float = 0.1) -> Sample | None:
        return self.wait_for(Sample, timeout_s)

    def latest_sample(self, timeout_s: float = 0.1) -> Sample | None:
        """Waits for a sample, then skips to the newest one already received (counts are
        cumulative, so skipped samples lose nothing)."""
        sample = self.wait_for(Sample, timeout_s)
        if sample is None:
            return None
        self._pending.extend(self.poll())
        newer = [e for e in self._pending if isinstance(e, Sample)]
        for e in newer:
            self._pending.remove(e)
        return newer[-1] if newer else sample

    def connect(self, timeout_s: float = 1.0, attempts: int = 3) -> msg.Identify:
        """The identify handshake; refuses a protocol version this host does not speak."""
        for _ in range(attempts):
            self._write(msg.encode_identify(self._seq))
            ident = self.wait_for(msg.Identify, timeout_s)
            if ident is not None:
                if ident.protocol_version != fr.PROTOCOL_VERSION:
                    raise LinkError(f"{self.name} speaks protocol version {ident.protocol_version}; "
                                    f"this host speaks version {fr.PROTOCOL_VERSION} (update the firmware or the host)")
                return ident
        raise LinkError(f"no answer from {self.name} within {attempts * timeout_s:g} s "
                        "(is the robot on, the port right, the baud rate right?)")

    def summary(self) -> dict:
        return self.stats.summary(self.decoder)

    @property
    def last_resync(self) -> str | None:
        """What the last resync of the STATE timeline took up, None if there was none."""
        return self.timeline.last_resync
