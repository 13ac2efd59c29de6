"""The same scenarios against both device models (Python firmware model, AVR image): each meets its
expectation, and the two agree within the tolerances stated here and in docs/firmware-in-the-loop.md."""
import functools
import math

import pytest

from device_models import DeviceModel, device  # noqa: F401  (device is a fixture)
from fil_timeline import arduino_byte_time_s
from host.kinematics import Kinematics
from host.link import Link
from host.protocol import messages as msg
from host.robot import load_robot

ROBOT = load_robot()
KIN = Kinematics(ROBOT)
DRIVES = {"straight": ((0.3, 0.0, 0.0), 3.0, 1), "turning": ((0.2, 0.15, 0.3), 4.0, 2)}  # twist, seconds, seed
# The image takes a command 7 byte times after the emulated radio delivered it (the robot-side
# module clocks the SET out at 9600 baud; FirmwareModel takes the chunk whole) and its Maestro
# needs 9 bytes at 58.8 kbaud more: together 8.9 ms of extra actuation delay, at the start and
# at the end of a drive alike, so the paths agree far better than the delay times the speed.
AGREE_POSITION_M = 0.01
AGREE_HEADING_DEG = 1.0
EXTRA_ACTUATION_S = 7 * arduino_byte_time_s(9600) + 9 * arduino_byte_time_s(57600)


@functools.lru_cache(maxsize=None)
def open_loop(model: str, drive: str) -> dict:
    """Fixed targets of a twist sent once per telemetry sample, then STOP; the pose 1 s later."""
    twist, seconds, seed = DRIVES[drive]
    link = Link.open(DeviceModel(model).url("empty", seed=seed))
    emu = link.port.emulator
    try:
        link.connect()
        first = link.next_sample(0.1)
        targets = KIN.targets_from_wheel_speeds(KIN.wheel_speeds_from_body_twist(*twist))
        samples = [first]
        while samples[-1].t_mcu_s < first.t_mcu_s + seconds:
            link.send_targets(targets)
            samples.append(link.next_sample(0.1))
        link.stop()
        emu.advance_to(emu.now + 1.0)
        start = emu.world.start
        x, y, phi = emu.plant.pose
        periods = [b.t_mcu_s - a.t_mcu_s for a, b in zip(samples, samples[1:])]
        return dict(dx=x - start.x_m, dy=y - start.y_m, phi=phi, periods=periods, lost=link.stats.lost_states)
    finally:
        link.close()


@functools.lru_cache(maxsize=None)
def sonar_at_start(model: str) -> tuple:
    """The first 0.5 s of readings in the paper's two-obstacle world, the robot at rest."""
    link = Link.open(DeviceModel(model).url("two_obstacles", seed=3))
    try:
        link.connect()
        readings = []
        while link.clock() < 0.5:
            s = link.next_sample(0.1)
            if s.new_sonar:
                readings.append((s.sonar_sensor, s.sonar_m))
        return tuple(readings)
    finally:
        link.close()


@functools.lru_cache(maxsize=None)
def safety_stop_delay(model: str) -> float:
    """From the host's write of its last SET until the targets driving the physics are 127."""
    link = Link.open(DeviceModel(model).url("empty", seed=1))
    emu = link.port.emulator
    try:
        link.connect()
        for _ in range(10):
            link.send_targets((200, 200, 200))
            link.next_sample(0.1)
        written = emu.now
        link.send_targets((200, 200, 200))
        t = written
        while emu.firmware.targets != (msg.NEUTRAL_TARGET,) * 3 and t < written + 1.0:
            t += 0.0002
            emu.advance_to(t)
        return emu.now - written
    finally:
        link.close()


@pytest.mark.parametrize("drive", sorted(DRIVES))
def test_open_loop_drive_lands_where_the_kinematics_say(device, drive):
    r = open_loop(device.name, drive)
    (vx, vy, wz), seconds, _ = DRIVES[drive]
    if wz == 0.0:
        # Shortfall: the first command is ~20-30 ms late and the motors lag by 80 ms.
        assert abs(r["dx"] - vx * seconds) < 0.05 and abs(r["dy"]) < 0.02 and abs(r["phi"]) < math.radians(2)
    else:
        assert abs(r["phi"] - wz * seconds) < math.radians(8)
    assert r["lost"] == 0


@pytest.mark.parametrize("drive", sorted(DRIVES))
def test_open_loop_drives_of_the_two_models_agree(drive):
    py, avr = open_loop("python", drive), open_loop("firmware", drive)
    gap = math.hypot(py["dx"] - avr["dx"], py["dy"] - avr["dy"])
    print(f"{drive}: python ({py['dx']:.4f}, {py['dy']:.4f}, {math.degrees(py['phi']):.2f} deg), "
          f"image ({avr['dx']:.4f}, {avr['dy']:.4f}, {math.degrees(avr['phi']):.2f} deg): {gap * 1000:.1f} mm apart")
    assert gap < AGREE_POSITION_M
    assert abs(math.degrees(py["phi"] - avr["phi"])) < AGREE_HEADING_DEG


def test_telemetry_period_is_15_ms(device):
    # The image samples in the first main-loop pass after each tick: its timestamps jitter by up
    # to one pass (< 0.4 ms, several 64 us units) where the Python model's are exact.
    periods = open_loop(device.name, "straight")["periods"]
    assert all(abs(p - 0.015) < 0.5e-3 for p in periods)
    assert abs(sum(periods) / len(periods) - 0.015) < 0.01e-3


def test_telemetry_periods_of_the_two_models_agree():
    py, avr = (open_loop(m, "straight")["periods"] for m in ("python", "firmware"))
    mean_py, mean_avr = sum(py) / len(py), sum(avr) / len(avr)
    print(f"mean STATE period: python {mean_py * 1e3:.4f} ms, image {mean_avr * 1e3:.4f} ms")
    assert abs(mean_py - mean_avr) < 0.05e-3


def test_sonars_see_the_first_obstacle_at_the_start(device):
    readings = sonar_at_start(device.name)
    assert [s for s, _ in readings] == [i % 6 for i in range(len(readings))] and len(readings) >= 12
    ahead = [m for s, m in readings if s == 0]
    # Obstacle at x = 1.5 m, radius 0.15 m; sensor 1 sits 0.175 m ahead of the centre.
    assert all(m == pytest.approx(1.5 - 0.15 - 0.175, abs=0.03) for m in ahead)
    assert all(m is None for s, m in readings if s != 0)  # open floor everywhere else


def test_sonar_readings_of_the_two_models_agree_within_1_cm():
    """The link gives metres of the wire's whole centimetres: within 1 cm is within 0.01 m plus rounding."""
    py, avr = sonar_at_start("python"), sonar_at_start("firmware")
    n = min(len(py), len(avr))
    print(f"python {py[:n]}\nimage  {avr[:n]}")
    assert n >= 12
    for (s_py, m_py), (s_avr, m_avr) in zip(py[:n], avr[:n]):
        assert s_py == s_avr
        assert (m_py is None and m_avr is None) or round(100 * abs(m_py - m_avr)) <= 1


def test_safety_stop_after_250_ms_of_silence(device):
    delay = safety_stop_delay(device.name)
    # 250 ms after the SET reached the MCU: the radio's 10 +- 9 ms and the host UART's 7.3 ms
    # before that, the image's extra actuation delay on top.
    assert 0.250 + 0.007 < delay < 0.250 + 0.030 + (EXTRA_ACTUATION_S if device.is_firmware else 0.0)


def test_safety_stop_timings_of_the_two_models_agree():
    py, avr = safety_stop_delay("python"), safety_stop_delay("firmware")
    print(f"silence -> neutral: python {py * 1e3:.2f} ms, image {avr * 1e3:.2f} ms "
          f"(expected gap {EXTRA_ACTUATION_S * 1e3:.2f} ms)")
    assert abs((avr - py) - EXTRA_ACTUATION_S) < 1e-3


def test_sonars_ping_in_the_order_sent_and_a_bad_order_is_refused(device):
    link = Link.open(device.url("empty", seed=1))
    try:
        link.connect()
        link.set_sonar_order((0, 7))  # sensor 7 of 0-5: refused, the order stays
        link.set_sonar_order((2, 3, 2, 1))
        seen = []
        while len(seen) < 14:
            sample = link.next_sample(0.5)
            assert sample is not None
            if sample.new_sonar:
                seen.append(sample.sonar_sensor)
        link.request_stats()
        stats = link.wait_for(dict, 1.0)
    finally:
        link.close()
    assert stats["bad_commands"] == 1
    # The boot order goes on while the commands travel (two frames at 9600 baud, plus the link's
    # latency) and its ping under way finishes; then the order, repeated.
    want = [2, 3, 2, 1, 2, 3, 2, 1]
    starts = [i for i in range(len(seen) - 7) if seen[i:i + 8] == want]
    assert starts and starts[0] <= 4, seen
    assert seen[:starts[0]] == list(range(starts[0])), seen
