"""The host's link against the emulated robot: handshake, unwrapping, latency, errors naming the port."""
import pytest
import serial

import sim_device
from host.link import Link, LinkError, Sample
from host.protocol import frames as fr
from host.protocol import messages as msg

sim_device.register()


def test_connect_identifies_the_emulated_firmware():
    link = Link.open("emu://empty?seed=1")
    ident = link.connect()
    assert ident.protocol_version == fr.PROTOCOL_VERSION
    assert ident.telemetry_period_ms == 15
    assert ident.sonar_angles_deg == (0, 60, 120, 180, 240, 300)
    assert ident.wheel_angles_deg == (30, 270, 150)
    assert ident.reset_cause_names() == ["power-on"]


def test_samples_are_mcu_timed_and_unwrapped_across_the_4_s_wrap():
    link = Link.open("emu://empty?seed=1")
    link.connect()
    samples = []
    while link.clock() < 9.0:
        s = link.next_sample(0.1)
        samples.append(s)
        link.send_targets((150, 150, 150))
    steps = [b.t_mcu_s - a.t_mcu_s for a, b in zip(samples, samples[1:])]
    assert all(abs(step - 0.015) < 0.0002 for step in steps)  # 64 us ticks of a 15 ms period
    assert samples[-1].t_mcu_s > 8.5  # past two wraps of the 16-bit, 64 us clock
    # Pure rotation: every wheel turns forward, and its count rises steadily, without jumps.
    for i in range(3):
        counts = [s.counts[i] for s in samples]
        assert all(b >= a for a, b in zip(counts, counts[1:]))
        assert counts[-1] > 250  # target 150: 17 steps past the dead zone, ~32 counts/s for 9 s


def test_encoder_counts_unwrap_past_16_bits():
    link = Link.open("emu://empty?seed=1")
    state_frames = []
    # Three counts a period (the wheels' top speed is 3.4) across the 16-bit boundary both ways.
    true_counts = [32760 + 3 * i for i in range(6)]
    for i, count in enumerate(true_counts):
        raw = ((count + 0x8000) & 0xFFFF) - 0x8000
        payload = msg.State(i * 235, 0, 0, (raw, -raw, 0), msg.SonarReading(None, None, False, 0)).to_payload()
        state_frames.append(fr.encode_frame(fr.Type.STATE, i, payload))
    link.port = _Replay(b"".join(state_frames))
    link.clock = link.port.clock
    counts = [link.next_sample(0.1).counts for _ in range(6)]
    assert [c[0] for c in counts] == true_counts
    assert [c[1] for c in counts] == [-c for c in true_counts]


class _Replay:
    """A port that plays bytes back, a few at a time, on a fake clock."""

    def __init__(self, data):
        self.data, self.t, self.name = bytearray(data), 0.0, "replay"

    def clock(self):
        return self.t

    @property
    def in_waiting(self):
        return min(len(self.data), 14)

    def read(self, n=1):
        self.t += 0.015
        out = bytes(self.data[:n])
        del self.data[:n]
        return out

    def write(self, data):
        return len(data)


def test_latency_is_measured_from_acknowledged_commands():
    link = Link.open("emu://empty?seed=1&latency_ms=30&jitter_ms=0")
    link.connect()
    while link.clock() < 3.0:
        link.next_sample(0.1)
        link.send_targets((127, 127, 127))
    summary = link.summary()
    # SET 7.3 ms + 30 ms radio + up to one 15 ms period + STATE 14.6 ms + 30 ms radio
    assert 80 <= summary["ack_latency_ms_p50"] <= 100
    assert summary["lost_states"] == 0 and summary["crc_errors"] == 0


def test_no_answer_names_the_port():
    link = Link(serial.serial_for_url("loop://", timeout=0.01), "loop://")
    # loop:// echoes our own IDENTIFY requests back: never a whole IDENTIFY reply.
    with pytest.raises(LinkError, match=r"no answer from loop:// within 0.1 s"):
        link.connect(timeout_s=0.05, attempts=2)
    assert link.decoder.counters.frames_ok == 0


def test_unknown_port_is_one_clear_error():
    with pytest.raises(LinkError, match=r"cannot open port /dev/does-not-exist"):
        Link.open("/dev/does-not-exist")


def test_a_protocol_version_it_does_not_speak_is_refused():
    ident = msg.Identify((9, 0, 0), 7, 0, 15, 250, 9600, (0,), (30, 270, 150), 1, 30, 5)
    reply = fr.encode_frame(fr.Type.IDENTIFY, 0, ident.to_payload())

    class Answering(_Replay):
        def write(self, data):
            self.data += reply
            return len(data)

    link = Link(Answering(b""), "fake")
    with pytest.raises(LinkError, match="speaks protocol version 7; this host speaks version 2"):
        link.connect(timeout_s=0.1)


def test_byte_loss_and_corruption_are_survived_and_counted():
    link = Link.open("emu://empty?seed=4&loss=0.002&corrupt=0.002")
    link.connect(attempts=5)
    got = 0
    while link.clock() < 20.0:
        if link.next_sample(0.2) is not None:
            got += 1
            link.send_targets((127, 127, 127))
    s = link.summary()
    emulator = link.port.emulator
    assert s["crc_errors"] > 0 and s["lost_states"] > 0
    assert got > 0.9 * 20.0 / 0.015
    assert emulator.firmware.parser.counters.crc_errors + emulator.firmware.stats.lost_commands > 0
    assert emulator.uplink.bytes_lost > 0 and emulator.uplink.bytes_corrupted > 0
    assert isinstance(link.next_sample(0.2), Sample)
