"""CRC-valid STATE frames with invented content never reach the host's clock, counts or lost_states."""
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sim_device
from host.link import Link, Sample
from host.protocol import frames as fr
from host.protocol import messages as msg
from host.robot import load_robot
from host.timeline import RESYNC_FRAMES, TICK_S

ROBOT = load_robot()
PERIOD_TICKS = round(ROBOT.link.telemetry_period_s / TICK_S)  # 234 ticks of 64 us: 15 ms
SPEED = (2, -1, 3)  # counts per period: below the wheels' top speed of 3.4 (95 rpm, 144 counts)
NO_SONAR = msg.SonarReading(None, None, False, 0)

sim_device.register()


class _Replay:
    """A port that plays frames back, one per read, 15 ms of host time apart."""

    def __init__(self, frames):
        self.frames, self.t, self.name = list(frames), 0.0, "replay"

    def clock(self):
        return self.t

    @property
    def in_waiting(self):
        return len(self.frames[0]) if self.frames else 0

    def read(self, n=1):
        self.t += ROBOT.link.telemetry_period_s
        return self.frames.pop(0) if self.frames else b""

    def write(self, data):
        return len(data)


def state_frame(i, ticks, counts, ack=0):
    raw = tuple(((c + 0x8000) & 0xFFFF) - 0x8000 for c in counts)
    return fr.encode_frame(fr.Type.STATE, i, msg.State(ticks & 0xFFFF, ack, 0, raw, NO_SONAR).to_payload())


def genuine(n, start_ticks=1000, start_counts=(500, -300, 20000), first=0):
    """n frames of a robot driving steadily: (ticks, counts) and the framed bytes."""
    states = [(start_ticks + (first + i) * PERIOD_TICKS, tuple(c + (first + i) * v for c, v in zip(start_counts, SPEED)))
              for i in range(n)]
    return states, [state_frame(first + i, t, c) for i, (t, c) in enumerate(states)]


IDENTIFY = fr.encode_frame(fr.Type.IDENTIFY, 0, msg.Identify(
    (1, 1, 0), fr.PROTOCOL_VERSION, 0, round(ROBOT.link.telemetry_period_s * 1000), 250, 9600,
    (0, 60, 120, 180, 240, 300), (30, 270, 150), 1, 30, 5).to_payload())


def replay(frames):
    """Every Sample the link makes of the frames, after the IDENTIFY that tells it the period, and the link."""
    port = _Replay([IDENTIFY, *frames])
    link = Link(port, "replay", ROBOT)
    samples = []
    while port.frames:
        samples += [e for e in link.poll() if isinstance(e, Sample)]
    return samples, link


def test_the_issues_forged_frame_moves_nothing():
    """The campaign's frame: time just behind the last (+4.19 s unwrapped), counts +20000."""
    states, frames = genuine(40)
    ticks, counts = states[19]
    forged = state_frame(7, ticks - 1, tuple(c + 20000 for c in counts))
    samples, link = replay(frames[:20] + [forged] + frames[20:])
    steps = [b.t_mcu_s - a.t_mcu_s for a, b in zip(samples, samples[1:])]
    assert len(samples) == 40
    assert max(steps) < 0.016  # the clock did not jump 4.19 s
    assert max(abs(b.counts[0] - a.counts[0]) for a, b in zip(samples, samples[1:])) == SPEED[0]
    summary = link.summary()
    assert summary["lost_states"] == 0  # not 279
    assert summary["rejected_states"] == 1 and summary["rejected_by_time"] == 1 and summary["resyncs"] == 0


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(forged=st.lists(st.tuples(st.integers(1, 38), st.integers(0, 0xFFFF),
                                 st.tuples(*[st.integers(-0x8000, 0x7FFF)] * 3)), min_size=1, max_size=3),
       start=st.integers(0, 0xFFFF))
def test_invented_frames_in_a_valid_stream_never_move_the_clock_or_odometry(forged, start):
    states, frames = genuine(40, start_ticks=start)
    clean, _ = replay(frames)
    stream = list(frames)
    for position, ticks, counts in sorted(forged, reverse=True):
        before_ticks, before_counts = states[position - 1]
        # What a robot could have sent (within 2.2 s and 1000 counts of the frame before) is not
        # invented: it may be accepted, and the property is about frames no robot sends.
        near_in_time = (ticks - before_ticks) & 0xFFFF <= 2.2 / TICK_S
        near_in_counts = all(abs(((c - b + 0x8000) & 0xFFFF) - 0x8000) <= 1000 for c, b in zip(counts, before_counts))
        if near_in_time and near_in_counts:
            continue
        stream.insert(position, state_frame(15, ticks, counts))
    samples, link = replay(stream)
    assert [(s.t_mcu_s, s.counts) for s in samples] == [(s.t_mcu_s, s.counts) for s in clean]
    assert link.stats.lost_states == 0 and link.stats.rejected_states == len(stream) - len(frames)


def test_a_frame_too_far_ahead_is_rejected_though_it_keeps_the_schedule():
    """200 periods (3.0 s) after the last, counts unchanged: on the schedule and within the
    wheels' reach, but beyond the half wrap the host's clock can tell apart: rejected."""
    states, frames = genuine(40)
    ticks, counts = states[19]
    far = state_frame(7, ticks + 200 * PERIOD_TICKS, counts)
    samples, link = replay(frames[:20] + [far] + frames[20:])
    assert len(samples) == 40 and max(b.t_mcu_s - a.t_mcu_s for a, b in zip(samples, samples[1:])) < 0.016
    assert link.summary()["rejected_by_time"] == 1


def test_a_reset_mcu_is_followed_after_a_few_consistent_frames_and_said():
    before, frames = genuine(20)
    after, restarted = genuine(20, start_ticks=3, start_counts=(0, 0, 0))
    samples, link = replay(frames + restarted)
    assert len(samples) == 20 + 20 - RESYNC_FRAMES + 1
    steps = [b.t_mcu_s - a.t_mcu_s for a, b in zip(samples, samples[1:])]
    assert all(step > 0 for step in steps) and max(steps) < 0.1  # the host's clock bridges the reset
    # No motion invented across the reset, none lost after it: the new counts continue the old.
    assert [b - a for a, b in zip(samples[19].counts, samples[-1].counts)] == [19 * v for v in SPEED]
    assert link.summary()["resyncs"] == 1 and "restarted" in link.last_resync


def test_a_late_frame_that_shifts_the_schedule_keeps_the_timeline():
    """The firmware reschedules from now after a pass later than a whole period: a phase shift."""
    states, frames = genuine(20)
    shift = PERIOD_TICKS // 2
    later, shifted = genuine(20, start_ticks=1000 + shift, first=20)
    samples, link = replay(frames + shifted)
    assert link.summary()["resyncs"] == 1 and "kept" in link.last_resync
    assert samples[-1].counts == later[-1][1]  # every count kept
    assert abs(samples[-1].t_mcu_s - samples[0].t_mcu_s - (later[-1][0] - states[0][0]) * TICK_S) < 1e-9


def test_an_echo_of_a_command_never_sent_is_rejected():
    states, frames = genuine(10)
    ticks, counts = states[5]
    echo = state_frame(5, ticks, counts, ack=9)  # the time and counts of a real frame
    port = _Replay([IDENTIFY] + frames[:5] + [echo] + frames[5:])
    link = Link(port, "replay", ROBOT)
    link.send_targets((127, 127, 127))  # seq 1: the only one the MCU may echo besides 0
    samples = []
    while port.frames:
        samples += [e for e in link.poll() if isinstance(e, Sample)]
    assert len(samples) == 10 and all(s.ack_seq == 0 for s in samples)
    assert link.summary()["rejected_by_ack"] == 1


def test_the_rejected_count_is_in_the_link_summary_of_an_emulated_run():
    link = Link.open("emu://empty?seed=4&loss=0.002&corrupt=0.002", robot=ROBOT)
    link.connect(attempts=5)
    while link.clock() < 5.0:
        link.next_sample(0.2)
        link.send_targets((160, 160, 160))
    summary = link.summary()
    assert {"rejected_states", "rejected_by_time", "rejected_by_counts", "rejected_by_ack", "resyncs"} <= set(summary)
    assert summary["rejected_states"] <= 2 and summary["resyncs"] == 0  # a lossy genuine stream passes


def test_the_period_is_the_mcus_own_from_identify():
    """A 115200-baud build streams every 10 ms whatever the robot description says."""
    ten_ms = round(0.010 / TICK_S)
    frames = [state_frame(i, 500 + i * ten_ms, (i, i, i)) for i in range(30)]
    identify = fr.encode_frame(fr.Type.IDENTIFY, 0, msg.Identify(
        (1, 1, 0), fr.PROTOCOL_VERSION, 0, 10, 250, 115200, (0,), (30, 270, 150), 1, 30, 5).to_payload())
    for stream in (frames, [identify] + frames):
        port = _Replay(stream)
        link = Link(port, "replay", ROBOT)
        samples = []
        while port.frames:
            samples += [e for e in link.poll() if isinstance(e, Sample)]
        assert len(samples) == 30 and link.stats.rejected_states == 0 and link.timeline.resyncs == 0
    assert link.timeline.limits.period_s == 0.010
