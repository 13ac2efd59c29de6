"""The encoders' sub-count zero: fitted to the counts after the start, on synthetic staircases and on the emulator."""
import math
import random
import urllib.parse

import numpy as np
import pytest

import sim_device
from host.control.config import load_controller_config
from host.control.start_offset import StartOffset, commanded_zero, fitted_zero

ONSETS = np.arange(0.0, 0.305, 0.01)
DELAYS = np.arange(0.0, 0.5025, 0.005)
TIME_CONSTANT_S = 0.08
from host.kinematics import Odometry
from host.planner import trajectory as tr
from host.robot import load_robot
from host.run import RunSpec, run

sim_device.register()
ROBOT, CFG = load_robot(), load_controller_config()


def staircase(phase, jitter, seed, onset_s=0.1, accel_counts_s2=150.0, window_s=0.6, dt=0.015):
    """Counts of a wheel at rest until onset_s, then accelerating: floor(travel + phase + noise)."""
    rng = random.Random(seed)
    t = np.arange(0.0, window_s + dt / 2, dt)
    travel = 0.5 * accel_counts_s2 * np.maximum(0.0, t - onset_s) ** 2
    return t, np.floor(travel + phase + np.array([rng.gauss(0.0, jitter) if jitter else 0.0 for _ in t]))


def commanded_staircase(phase, jitter, seed, gain=1.0, dead_zone_counts_s=0.0, delay_s=0.04, window_s=0.8, dt=0.015,
                        start_s=0.1):
    """A wheel commanded to move off at start_s and then weave (a speed swinging by half its mean,
    as the heading's weave asks): the commands (counts/s) and the counts of a motor of another
    gain and dead zone than the nominal, through a first-order lag, read as floor(travel + phase + noise)."""
    rng = random.Random(seed)
    t = np.arange(0.0, window_s + dt / 2, dt)
    command = np.where(t >= start_s, 80.0 + 40.0 * np.sin(2 * np.pi * (t - start_s) / 0.8), 0.0)
    fine = np.arange(0.0, window_s + dt, 0.0005)
    held = command[np.maximum(np.searchsorted(t, fine - delay_s, side="right") - 1, 0)] * (fine >= delay_s)
    driven = gain * np.sign(held) * np.maximum(0.0, np.abs(held) - dead_zone_counts_s)
    speed = np.zeros_like(fine)
    for k in range(1, len(fine)):
        speed[k] = speed[k - 1] + (driven[k - 1] - speed[k - 1]) * 0.0005 / TIME_CONSTANT_S
    travel = np.interp(t, fine, np.cumsum(speed) * 0.0005)
    noise = np.array([rng.gauss(0.0, jitter) if jitter else 0.0 for _ in t])
    return t, command, np.floor(travel + phase + noise)


@pytest.mark.parametrize("jitter", [0.0, 0.5])
@pytest.mark.parametrize("gain, dead_zone", [(1.0, 0.0), (0.6, 15.0), (1.4, -5.0)])
def test_the_commanded_motion_finds_the_zero_where_a_polynomial_cannot_follow(jitter, gain, dead_zone):
    # A weave in the first half second: the polynomial moving off cannot follow it, the commanded
    # motion can, whatever the motor's gain and dead zone against the nominal map.
    commanded, polynomial, first = [], [], []
    for seed in range(30):
        phase = random.Random(300 + seed).random()
        t, command, counts = commanded_staircase(phase, jitter, seed, gain, dead_zone)
        commanded.append(commanded_zero(t, counts[:, None], t, command[:, None], TIME_CONSTANT_S, DELAYS)[0]
                         - (phase - 0.5))
        polynomial.append(fitted_zero(t, counts, ONSETS) - (phase - 0.5))
        first.append(counts[0] - (phase - 0.5))
    rms, poly_rms, first_rms = (float(np.sqrt(np.mean(np.square(e)))) for e in (commanded, polynomial, first))
    assert rms < poly_rms and rms < first_rms, (rms, poly_rms, first_rms)
    if jitter:  # a noiseless encoder's readings at rest say little (above): less to gain
        assert rms < 0.2 and rms < 0.3 * first_rms, (rms, first_rms)


def test_with_commands_a_long_wait_at_rest_keeps_only_what_reaches_the_window():
    errors = []
    for seed in range(20):
        phase = random.Random(400 + seed).random()
        t, command, counts = commanded_staircase(phase, 0.5, seed, start_s=3.0, window_s=4.0)
        offset = StartOffset(0.5, TIME_CONSTANT_S, 0.5)
        for ti, ui, ci in zip(t, command, counts):
            if offset.add(ti, (ci, ci, ci)):
                break
            offset.commanded(ti, (ui, ui, ui))
        assert offset.done and len(offset._cmd_t) < 2.0 / 0.015  # noqa: SLF001 - bounded: not the 3 s at rest
        errors.append(counts[0] + offset.shift_counts[0] - (phase - 0.5))
    assert float(np.sqrt(np.mean(np.square(errors)))) < 0.2


@pytest.mark.parametrize("jitter", [0.0, 0.5])
def test_the_fitted_zero_is_the_staircase_midline_at_rest(jitter):
    # The zero that leaves the counts unbiased once the wheel turns is phase - 1/2; the first
    # reading is floor(phase + noise): off by up to a count.
    errors, first_errors = [], []
    for seed in range(40):
        phase = random.Random(100 + seed).random()
        t, counts = staircase(phase, jitter, seed)
        errors.append(fitted_zero(t, counts, ONSETS) - (phase - 0.5))
        first_errors.append(counts[0] - (phase - 0.5))
    rms, first_rms = (float(np.sqrt(np.mean(np.square(e)))) for e in (errors, first_errors))
    if jitter:
        assert rms < 0.25 and rms < 0.5 * first_rms
    else:  # at rest a noiseless encoder reads its floor, whatever the phase: less to gain
        assert rms < first_rms


def test_the_shift_comes_once_after_the_window_and_never_when_off():
    t, counts = staircase(0.7, 0.5, 1, window_s=1.0)
    offset = StartOffset(0.4)
    ready = [offset.add(ti, (c, c + 5, c - 5)) for ti, c in zip(t, counts)]
    assert ready.count(True) == 1
    moved = next(ti for ti, c in zip(t, counts) if abs(c - counts[0]) >= 3)
    assert t[ready.index(True)] == pytest.approx(moved + 0.4, abs=0.016)
    assert 0.05 < abs(offset.shift_counts[0]) < 1.5 and offset.shift_counts == pytest.approx((offset.shift_counts[0],) * 3)
    assert all(type(s) is float for s in offset.shift_counts)  # numpy scalars would slow every later step
    off = StartOffset(0.0)
    assert not any(off.add(ti, (c, c, c)) for ti, c in zip(t, counts)) and off.shift_counts is None


def test_a_long_wait_at_rest_before_moving_off_finds_the_same_zero():
    # A robot that stands for seconds first (a route being planned): only the time around its
    # moving off is kept, and the zero comes out as after a prompt start.
    errors = {}
    for wait_s in (0.06, 3.0):
        e = []
        for seed in range(30):
            phase = random.Random(200 + seed).random()
            t, counts = staircase(phase, 0.5, seed, onset_s=wait_s, window_s=wait_s + 0.7)
            offset = StartOffset(0.4)
            for ti, c in zip(t, counts):
                if offset.add(ti, (c, c, c)):
                    break
            assert offset.done
            e.append(counts[0] + offset.shift_counts[0] - (phase - 0.5))
        errors[wait_s] = float(np.sqrt(np.mean(np.square(e))))
    assert errors[3.0] < 0.3 and errors[0.06] < 0.3, errors
    assert len(offset._t) < 1.3 / 0.015  # noqa: SLF001 - bounded: not the 3 s at rest


def test_counts_across_the_counters_wrap_give_the_same_zero():
    t, counts = staircase(0.3, 0.0, 2)
    assert counts[-1] - counts[0] > 3  # so that the wrapped counts do cross the wrap
    plain, wrapped = StartOffset(0.6), StartOffset(0.6)
    for ti, c in zip(t, counts):
        plain.add(ti, (c, c, c))
        # Counts arrive signed (messages.py): near the wrap they jump from 32767 to -32768.
        wrapped.add(ti, tuple(((int(c) + 32765 + 0x8000) & 0xFFFF) - 0x8000 for _ in range(3)))
    assert wrapped.shift_counts == pytest.approx(plain.shift_counts)


@pytest.mark.parametrize("controller", ["pid", "fapc"])  # the odometry's pose; the observers' own
def test_with_the_fitted_zero_the_heading_is_nearer_the_truth(controller):
    # The sign and the wiring of the shift: the heading's mean error over the run against the
    # emulator's, with the zero fitted and with the first reading as the zero (6 seeds).
    # The PID without its derivative term: on the encoders' jitter it shakes the wheels, and the
    # heading error that adds (0.0052 rad either way, against 0.0026 with the fitted zero at kd = 0)
    # hides the zero's; the test is of the shift's wiring, not of the PID's tuning (docs/control.md).
    def heading_error_rms(window_s):
        cfg = type(CFG)({**CFG.values, "estimation.start_offset_window_s": window_s, "pid.kd": 0.0}, "test")
        errors = []
        for seed in (1, 2, 3, 4, 5, 6):
            record = run(RunSpec(ROBOT, cfg, "emu://empty?" + urllib.parse.urlencode({"seed": seed, "encoder_noise": 0.5}),
                                 reference=tr.line(1.5, 0.3, 0.5), controller=controller, avoid=False)).record
            rows = [r for r in record.rows if r["t_s"] > 1.0]
            errors.append(sum(r["heading_rad"] - r["true_heading_rad"] for r in rows) / len(rows))
        return math.sqrt(sum(e * e for e in errors) / len(errors))

    assert heading_error_rms(0.6) < 0.6 * heading_error_rms(0.0)


def test_odometry_shift_turns_the_heading_as_the_counts_would():
    a, b = Odometry(ROBOT, counts=(0, 0, 0)), Odometry(ROBOT, counts=(0, 0, 0))
    a.update((1, 1, 1), 0.01)
    b.shift((1.0, 1.0, 1.0))
    assert b.pose.heading_rad == pytest.approx(a.pose.heading_rad)
    assert a.pose.heading_rad == pytest.approx(ROBOT.meters_per_count / ROBOT.wheels.center_distance_m, rel=0.01)


@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_on_the_emulator_the_zero_is_found_within_a_fraction_of_a_count(noise):
    # The emulator's encoders read floor(angle + phase + noise): at rest the unbiased zero is
    # phase - 1/2, which the emulator knows.
    found_errors, first_errors = [], []
    for seed in (1, 2, 3, 4):
        outcome = run(RunSpec(ROBOT, CFG, "emu://empty?" + urllib.parse.urlencode({"seed": seed, "encoder_noise": noise}),
                              reference=tr.line(1.0, 0.3, 0.5), avoid=False))
        record = outcome.record
        ideal = [p - 0.5 for p in outcome.emulator._encoder_phase]  # noqa: SLF001 - the truth, for the comparison only
        found_errors += [z - i for z, i in zip(record.encoder_zero_counts, ideal)]
        first_errors += [f - i for f, i in zip(record.encoder_first_counts, ideal)]
    found_rms = math.sqrt(sum(e * e for e in found_errors) / len(found_errors))
    first_rms = math.sqrt(sum(e * e for e in first_errors) / len(first_errors))
    # Noiseless, the readings at rest say little (above): the gain is small on a straight line.
    assert found_rms < 0.3 and found_rms < (0.6 if noise else 1.0) * first_rms, (found_rms, first_rms)


def test_on_the_paper_run_the_commanded_motion_beats_the_polynomial():
    # The two-obstacle run weaves from the start: there the commands tell the fit what the
    # polynomial cannot follow. Both fits on the same kept counts, against the emulator's phase;
    # a session that gave the wheels each other's commands would lose most of the gain.
    from host.eval.avoidance_runs import avoidance_run

    commanded, polynomial = [], []
    for seed in range(1, 9):
        result = avoidance_run("two_obstacles", seed, False, ROBOT, CFG)
        record, offset = result["record"], result["record"].start_offset
        ideal = [z - f for z, f in zip(result["encoder_zero_truth"], record.encoder_first_counts)]
        assert offset.shift_counts == offset.fit(use_commands=True)
        commanded += [z - i for z, i in zip(offset.fit(use_commands=True), ideal)]
        polynomial += [z - i for z, i in zip(offset.fit(use_commands=False), ideal)]
    rms, poly_rms = (math.sqrt(sum(e * e for e in errors) / len(errors)) for errors in (commanded, polynomial))
    assert rms < 0.8 * poly_rms, (rms, poly_rms)
