"""The raw-protocol images (megaatmega2560_raw, _raw_confirm) under simavr: what noise and a host's
stream can do to the motors, and the host's warning when it meets such a robot."""
import json
import math
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest

from device_models import require_firmware_in_the_loop
from host.protocol import raw
from host.protocol.messages import MAX_TARGET as FULL, NEUTRAL_TARGET as NEUTRAL
from sim_device.channel import ChannelParams
from sim_device.emulator import Emulator, EmulatorConfig

ROOT = Path(__file__).resolve().parent.parent
RAW_ELF = ROOT / "build" / "megaatmega2560_raw" / "firmware.elf"
CONFIRM_ELF = ROOT / "build" / "megaatmega2560_raw_confirm" / "firmware.elf"
SLEW_STEP = int(re.search(r"#define KIWI_RAW_SLEW_STEP (\d+)",
                          (ROOT / "firmware" / "include" / "kiwi_config.h").read_text()).group(1))


def _image(elf: Path) -> str:
    require_firmware_in_the_loop()
    if not elf.is_file():
        pytest.fail(f"{elf} is missing (`make firmware` builds it)", pytrace=False)
    return str(elf)


def _emulator(elf: Path, seed: int = 1) -> Emulator:
    # A steady downlink: the bytes reach the RX pin back to back, so no gap resync helps.
    return Emulator(EmulatorConfig(world="empty", seed=seed, firmware_elf=_image(elf),
                                   downlink=ChannelParams(latency_s=0.010, jitter_s=0.0)))


def _noise(emu: Emulator, seconds: float, seed: int) -> bytes:
    rng = random.Random(seed)
    byte_s = emu.downlink.params.byte_time_s
    noise = bytes(rng.randrange(256) for _ in range(int(seconds / byte_s)))
    for i in range(0, len(noise), 10):
        emu.host_write(noise[i:i + 10])
        emu.advance_to(emu.now + 10 * byte_s)
    emu.advance_to(emu.now + 0.05)
    return noise


@pytest.fixture(scope="module")
def noisy():
    emu = _emulator(RAW_ELF, seed=3)
    noise = _noise(emu, 3.0, seed=3)
    yield emu, noise
    emu.close()


def test_noise_forms_motion_packets(noisy):
    _, noise = noisy
    motion = [p for p in raw.RawPacketDecoder().feed(noise) if p[0] in (raw.MODE_SET, raw.MODE_SET_REPORT)]
    assert len(motion) > 10  # the parser does accept them: what they may do is what is limited


def test_no_noise_packet_moves_a_wheel_more_than_one_step_beyond_its_target(noisy):
    emu, _ = noisy
    current, steps = [NEUTRAL] * 3, 0
    for _, channel, target in emu.firmware.maestro_log:
        was, now = current[channel] - NEUTRAL, target - NEUTRAL
        same_side = now == 0 or (now > 0) == (was > 0)
        assert abs(now) <= (abs(was) if same_side else 0) + SLEW_STEP, (channel, current[channel], target)
        steps += target != current[channel]
        current[channel] = target
    assert steps > 10


def test_three_seconds_of_noise_move_the_robot_far_less_than_an_unlimited_image(noisy):
    emu, _ = noisy
    # The image without the limit drove 1.01 m at this seed (tools/bench_raw_noise.py, docs/protocol.md).
    print(f"path {emu.plant.distance_m:.3f} m")
    assert emu.plant.distance_m < 0.5


def test_a_host_stream_at_15_ms_reaches_full_target_with_its_eighth_packet():
    emu = _emulator(RAW_ELF)
    try:
        while emu.now < 0.5:
            emu.host_write(raw.encode_raw(raw.MODE_SET, (FULL, FULL, FULL)))
            emu.advance_to(emu.now + 0.015)
        log = emu.firmware.maestro_log
        t_full = max(min(t for t, channel, target in log if channel == c and target == FULL) for c in range(3))
        needed = sum(1 for t, _ in emu.firmware.downlink_log if t <= t_full)
        assert needed == math.ceil((FULL - NEUTRAL) / SLEW_STEP)
        emu.host_write(raw.encode_raw(raw.MODE_SET, (NEUTRAL,) * 3))
        emu.advance_to(emu.now + 0.03)
        assert emu.firmware.targets == (NEUTRAL,) * 3  # the stop acts at once
    finally:
        emu.close()


def test_the_confirm_image_ignores_noise_and_obeys_pairs():
    emu = _emulator(CONFIRM_ELF, seed=3)
    try:
        _noise(emu, 3.0, seed=3)
        assert all(target == NEUTRAL for _, _, target in emu.firmware.maestro_log)
        assert emu.plant.distance_m == 0.0
        emu.advance_to(emu.now + 0.3)  # the noise's last partial packet is dropped by the silence
        emu.host_write(raw.encode_raw(raw.MODE_SET, (140, NEUTRAL, 120)) * 2)
        emu.advance_to(emu.now + 0.03)
        assert emu.firmware.targets == (140, NEUTRAL, 120)
    finally:
        emu.close()


def _kiwi(*args):
    return subprocess.run([sys.executable, "-m", "host.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def test_kiwi_info_warns_about_a_raw_robot_and_reports_it():
    result = _kiwi("info", "--port", f"emu://empty?firmware={_image(RAW_ELF)}", "--json")
    assert result.returncode == 0, result.stderr
    assert "warning:" in result.stderr and "no integrity check" in result.stderr
    assert "noise on the link can move the robot" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    report = json.loads(result.stdout)
    assert report["protocol"] == "raw" and report["wheel_counts_per_s"] == [0, 0, 0]


def test_driving_a_raw_robot_says_what_it_is_in_one_line():
    result = _kiwi("drive", "--port", f"emu://empty?firmware={_image(RAW_ELF)}", "--vx", "0.1", "--for", "0.5")
    assert result.returncode == 2
    line, = result.stderr.strip().splitlines()
    assert "raw protocol" in line and "no integrity check" in line and "framed protocol" in line
