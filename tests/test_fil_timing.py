"""The real AVR image under simavr, driven by the unmodified host: timing measured on its pins and UARTs."""
import statistics
from types import SimpleNamespace

import pytest

from device_models import FIRMWARE, require_firmware_in_the_loop
from fil_timeline import arduino_byte_time_s, rx_pin_frames, uplink_states
from host.link import Link
from host.protocol import frames as fr
from host.protocol import messages as msg

TARGETS = [(200, 60, 127), (180, 70, 120), (150, 100, 90)]
SETS = 30
RUN_S = 3.0


@pytest.fixture(scope="module")
def run():
    """Identify, 30 SETs one per telemetry sample, then silence until 3 s, then STATS."""
    require_firmware_in_the_loop()
    link = Link.open(FIRMWARE.url("empty", seed=1))
    emu = link.port.emulator
    ident = link.connect()
    for i in range(SETS):
        link.send_targets(TARGETS[i % 3])
        link.next_sample(0.1)
    samples = []
    while emu.now < RUN_S:
        sample = link.next_sample(0.1)
        if sample is not None:
            samples.append(sample)
    link.request_stats()
    stats = link.wait_for(dict, 1.0)
    yield SimpleNamespace(link=link, emu=emu, fw=emu.firmware, ident=ident, stats=stats, samples=samples)
    link.close()


def test_identify_handshake_through_the_unmodified_host(run):
    ident = run.ident
    assert ident.protocol_version == fr.PROTOCOL_VERSION
    assert ident.firmware_version == (1, 1, 0)
    assert ident.telemetry_period_ms == 15 and ident.command_timeout_ms == 250 and ident.link_baud == 9600
    assert ident.sonar_angles_deg == (0, 60, 120, 180, 240, 300) and ident.wheel_angles_deg == (30, 270, 150)
    assert ident.reset_cause_names() == ["power-on"]
    assert run.fw.stats.warnings == {}  # no trigger, echo, encoder or Mini SSC anomaly seen by the harness


def test_sonar_trigger_pulse_is_5_us(run):
    widths_us = [w * 1e6 for _, _, w in run.fw.trigger_log]
    assert len(widths_us) >= 90  # 3 s of pings, one each 30 ms
    print(f"trigger width {min(widths_us):.3f}-{max(widths_us):.3f} us over {len(widths_us)} pings")
    assert all(2.0 <= w <= 10.0 for w in widths_us)  # PING))) datasheet: 2 us minimum, 5 us typical
    assert statistics.mean(widths_us) == pytest.approx(5.0, abs=0.5)


def test_pings_of_different_sensors_are_at_least_30_ms_apart(run):
    pings = list(run.fw.trigger_log)
    assert [s for _, s, _ in pings] == [i % 6 for i in range(len(pings))]  # round robin, one at a time
    gaps_ms = [(b[0] - a[0]) * 1e3 for a, b in zip(pings, pings[1:])]
    print(f"ping spacing {min(gaps_ms):.3f}-{max(gaps_ms):.3f} ms")
    assert min(gaps_ms) >= 30.0
    assert max(gaps_ms) < 30.5  # no echo is longer than the 18.5 ms no-echo pulse: the spacing rules


def test_telemetry_period_on_the_uart_and_in_the_timestamps(run):
    states = uplink_states(run.fw.uplink_log)
    # The IDENTIFY reply (31 bytes) queues ahead of telemetry and drains at 0.4 byte per period:
    # until ~1.2 s the STATE frames leave back to back (14 byte times, 14.56 ms apart).
    settled = [t for t, _ in states if 1.5 <= t <= RUN_S]
    periods_ms = [(b - a) * 1e3 for a, b in zip(settled, settled[1:])]
    print(f"STATE start-bit period on TX3 {min(periods_ms):.3f}-{max(periods_ms):.3f} ms, "
          f"mean {statistics.mean(periods_ms):.4f} ms over {len(periods_ms)}")
    assert len(periods_ms) >= 90
    assert all(abs(p - 15.0) <= 0.5 for p in periods_ms)
    ticks = [int.from_bytes(c[2:4], "little") for _, c in states]
    stamps_ms = [((b - a) & 0xFFFF) * msg.TIME_UNIT_US / 1000 for a, b in zip(ticks, ticks[1:])]
    assert all(abs(s - 15.0) < msg.TIME_UNIT_US / 1000 for s in stamps_ms)  # sampled every 15 ms exactly
    assert run.link.stats.lost_states == 0 and run.stats["tx_skipped"] == 0


def test_command_frame_to_maestro_bytes_latency(run):
    sets = [(t, f) for t, f in rx_pin_frames(run.fw.downlink_log) if f.type == fr.Type.SET]
    assert len(sets) == SETS
    maestro = list(run.fw.maestro_log)
    first, last = [], []
    for t_in, frame in sets:
        after = [m for m in maestro if m[0] > t_in][:3]
        assert [(ch, target) for _, ch, target in after] == list(enumerate(frame.payload))
        first.append(after[0][0] - t_in)
        last.append(after[2][0] - t_in)
    print(f"SET last byte in at RX3 -> channel 0 packet done {min(first) * 1e3:.3f}-{max(first) * 1e3:.3f} ms, "
          f"channel 2 done {min(last) * 1e3:.3f}-{max(last) * 1e3:.3f} ms")
    # One main-loop pass to parse and dispatch, then 3 and 9 Mini SSC bytes at 58.8 kbaud.
    maestro_byte = arduino_byte_time_s(57600)
    assert min(first) >= 3 * maestro_byte and max(first) < 3 * maestro_byte + 0.5e-3
    assert min(last) >= 9 * maestro_byte and max(last) < 9 * maestro_byte + 0.5e-3


def test_motors_go_to_neutral_250_ms_after_the_host_falls_silent(run):
    t_last, _ = [(t, f) for t, f in rx_pin_frames(run.fw.downlink_log) if f.type == fr.Type.SET][-1]
    neutral = [m for m in run.fw.maestro_log if m[0] > t_last and m[2] == msg.NEUTRAL_TARGET]
    assert [ch for _, ch, _ in neutral[:3]] == [0, 1, 2]
    delay_ms = (neutral[2][0] - t_last) * 1e3
    print(f"last SET in at RX3 -> all three motors at 127: {delay_ms:.3f} ms")
    assert 250.0 <= delay_ms <= 250.0 + 15.0
    assert run.stats["timeout_stops"] == 1
    assert run.samples[-1].holding
    assert max(abs(w) for w in run.emu.plant.wheel_speeds_rad_s) < 1e-3


def test_main_loop_is_never_busy_for_more_than_1_ms(run):
    fw = run.fw
    passes_per_s = fw.stats.loop_passes / run.emu.now
    print(f"longest main-loop pass {fw.stats.longest_pass_s * 1e6:.1f} us at {fw.stats.longest_pass_at_s:.4f} s; "
          f"{passes_per_s:.0f} passes/s")
    assert 5_000 < passes_per_s < 200_000  # the meter sees every pass (an idle pass is ~30 us)
    assert 0.0 < fw.stats.longest_pass_s < 1e-3


def test_encoder_edges_are_decoded_without_an_illegal_transition(run):
    assert all(run.stats[f"encoder_illegal_{i}"] == 0 for i in (1, 2, 3))
    assert run.emu.plant.distance_m > 0.05
    # At rest now: the MCU's cumulative counts are the plant's, edge for edge.
    assert run.samples[-1].counts == run.emu._encoder_counts()
    assert run.stats["frames_ok"] == 1 + SETS + 1 and run.stats["crc_errors"] == 0 and run.stats["junk_bytes"] == 0
