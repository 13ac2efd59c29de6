"""Garbage, truncated and corrupted frames sent to the real image: it keeps running, no motor moves,
and its STATS counters say exactly what its parser saw (the host's decoder runs the same algorithm)."""
import random
from types import SimpleNamespace

import pytest

from device_models import FIRMWARE, require_firmware_in_the_loop
from fil_timeline import uplink_states
from host.link import Link
from host.protocol import frames as fr
from host.protocol import messages as msg


def _hostile_bytes() -> bytes:
    rng = random.Random(6)
    garbage = bytes(rng.randrange(256) for _ in range(400))
    good = msg.encode_set(9, (200, 200, 200))
    truncated = b"".join(good[:n] for n in range(1, len(good)))  # every truncation of a SET
    one_bit = b"".join(bytes(good[:i // 8]) + bytes((good[i // 8] ^ (1 << i % 8),)) + good[i // 8 + 1:]
                       for i in range(8, 8 * len(good)))  # every 1-bit error after the sync byte
    syncs = bytes((fr.SYNC,)) * 20  # a run of sync bytes costs one junk byte each
    refused = fr.encode_frame(fr.Type.SET, 10, bytes((255, 255, 255)))  # valid CRC, target 255
    return garbage + truncated + one_bit + syncs + refused


def _expected_counters(stream: bytes) -> dict:
    """What the firmware's parser and dispatcher count (docs/protocol.md) for these bytes."""
    decoder = fr.FrameDecoder(fr.DOWNLINK)
    frames = decoder.feed(stream)
    c = decoder.counters
    bad = [f for f in frames if f.type in (fr.Type.SET, fr.Type.SET_REPORT) and max(f.payload) > msg.MAX_TARGET]
    lost, last = 0, None
    for f in frames:  # refused commands do not advance the acknowledged sequence
        if f in bad:
            continue
        if last is not None:
            lost += (f.seq - last - 1) & 0x0F
        last = f.seq
    return dict(frames_ok=c.frames_ok, crc_errors=c.crc_errors, bad_headers=c.bad_headers, junk_bytes=c.junk_bytes,
                bad_commands=len(bad), lost_commands=lost)


@pytest.fixture(scope="module")
def hostile():
    require_firmware_in_the_loop()
    link = Link.open(FIRMWARE.url("empty", seed=4))
    emu = link.port.emulator
    ident = link.connect()
    identify_bytes = msg.encode_identify(1)  # the Link numbers its first command 1
    attack = _hostile_bytes()
    start = emu.now
    for i in range(0, len(attack), 50):  # as a noisy radio would deliver it, in bursts
        link.port.write(attack[i:i + 50])
        link.next_sample(0.1)
    samples = []
    while emu.now < start + len(attack) * 10 / 9600 + 0.3:  # until it has all crossed the link
        samples.append(link.next_sample(0.1))
    again = link.connect(attempts=1)
    link.request_stats()
    stats = link.wait_for(dict, 1.0)
    sent = identify_bytes + attack + msg.encode_identify(2) + msg.encode_stats(3)
    yield SimpleNamespace(link=link, emu=emu, fw=emu.firmware, ident=ident, again=again, stats=stats,
                          samples=samples, expected=_expected_counters(sent), start=start)
    link.close()


def test_the_attack_holds_no_whole_command():
    frames = fr.FrameDecoder(fr.DOWNLINK).feed(_hostile_bytes())
    assert [(f.type, tuple(f.payload)) for f in frames] == [(fr.Type.SET, (255, 255, 255))]


def test_it_keeps_running_and_still_identifies(hostile):
    assert hostile.again == hostile.ident
    assert hostile.stats is not None
    assert hostile.fw.stats.loop_passes / hostile.emu.now > 5_000
    assert hostile.fw.stats.longest_pass_s < 1e-3  # the flood does not stretch a pass past 1 ms


def test_the_telemetry_period_holds_through_the_attack(hostile):
    stamps = [int.from_bytes(c[2:4], "little") for _, c in uplink_states(hostile.fw.uplink_log)]
    steps_ms = [((b - a) & 0xFFFF) * msg.TIME_UNIT_US / 1000 for a, b in zip(stamps, stamps[1:])]
    assert len(steps_ms) > 50
    assert all(abs(s - 15.0) < 0.5 for s in steps_ms)
    assert hostile.link.stats.lost_states == 0 and hostile.stats["tx_skipped"] == 0


def test_no_motor_moves(hostile):
    assert hostile.fw.maestro_log and all(target == msg.NEUTRAL_TARGET for _, _, target in hostile.fw.maestro_log)
    assert all(s.holding for s in hostile.samples)
    assert hostile.emu.plant.distance_m == 0.0 and hostile.stats["timeout_stops"] == 0


def test_the_counters_say_what_happened(hostile):
    stats, expected = hostile.stats, hostile.expected
    print(f"STATS {stats}\nexpected {expected}")
    assert expected["crc_errors"] > 50 and expected["junk_bytes"] > 400 and expected["bad_headers"] > 10
    for name, value in expected.items():
        assert stats[name] == value, name
    assert hostile.samples[-1].flags & msg.FLAG_LINK_ERROR  # raised until the STATS request clears it
