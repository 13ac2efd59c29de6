"""The MCU's timeline as the host follows it: unwrapping STATE time and counts, refusing implausible frames, resync.

A STATE frame has only a CRC-8: random bytes pass it about once per megabyte and a frame with 4
or more bit errors one time in 256 (docs/protocol.md). So a CRC-valid STATE is accepted only when
the robot could have sent it after the last accepted one: its time step is a whole number of
telemetry periods (frames may be lost) within MAX_GAP_S, no encoder moved faster than the wheels'
top speed allows over that step, and (checked by the link) it echoes a command sequence number
the host has sent. A rejected frame moves nothing: not the clock, the counts, lost_states, nor
the controller. After a genuine MCU reset (its clock and counts restart) or a long silence every
frame is implausible against the old timeline but consistent with its neighbours: after
RESYNC_FRAMES such frames in a row the host takes up the new timeline and counts a resync.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from host.protocol import messages as msg

TICK_S = msg.TIME_UNIT_US * 1e-6
WRAP_S = msg.TIME_WRAP_TICKS * TICK_S

# The firmware sends STATE at the first main-loop pass after its tick; under simavr the
# timestamps stray at most 2 ticks (128 us) from the period. A fifth of the period (3 ms at
# 15 ms) leaves room for a slow pass and still refuses four random time steps in five.
PHASE_TOLERANCE = 0.2
# The host tells the 4.194 s wraps apart by its own clock, which is sound for steps below half
# the wrap: a longer silence is taken up again by the resync rule.
MAX_GAP_S = WRAP_S / 2
# A wheel pushed or rolling free may outrun its motor, and the description may be off (the
# tests drive emulated motors 40 % faster than described): twice the no-load speed is a bound
# no working wheel reaches, and still refuses counts that jump thousands.
SPEED_MARGIN = 2.0
# Quantisation (one count either side of an edge) and edge jitter in a difference of two counts.
COUNT_SLACK = 4
# Frames in a row, each consistent with the one before but not with the accepted timeline, that
# make the host take up their timeline (60 ms at 15 ms telemetry): random frames never form a
# chain this long (each link passes about once in 10^6), a reset MCU does at once.
RESYNC_FRAMES = 4
# A resync keeps the old clock only if the MCU's step agrees with the host's clock this well: the
# link's delay varies by tens of ms (Bluetooth), a restarted clock's step is anywhere in the wrap.
CLOCK_AGREEMENT_S = 0.2


@dataclass(frozen=True)
class StateLimits:
    """What a genuine STATE stream can do: its period (None in poll mode: any forward step) and
    the wheels' top speed in encoder counts per second."""
    period_s: float | None
    max_counts_per_s: float

    @classmethod
    def for_robot(cls, robot, period_s: float | None) -> StateLimits:
        """The top speed from the robot description: motor no-load speed times counts per turn."""
        return cls(period_s, robot.motor.no_load_rpm / 60.0 * robot.encoder.counts_per_rev)


@dataclass(frozen=True)
class Point:
    """One STATE as received (raw 16-bit fields, host time) and where it lies on the timeline."""
    raw_ticks: int
    raw_counts: tuple[int, int, int]
    host_s: float
    ack: int
    ticks: int = 0  # unwrapped MCU time in ticks
    counts: tuple[int, int, int] = (0, 0, 0)  # cumulative counts


def step_ticks(a: Point, raw_ticks: int, host_s: float) -> int:
    """MCU ticks from a to a frame stamped raw_ticks, arriving at host_s: the 16-bit difference
    plus the whole wraps the host's clock says passed."""
    delta = (raw_ticks - a.raw_ticks) & 0xFFFF
    wraps = max(0, round((host_s - a.host_s - delta * TICK_S) / WRAP_S))
    return delta + wraps * msg.TIME_WRAP_TICKS


def count_steps(a: Point, raw_counts) -> tuple[int, int, int]:
    """Signed count differences, each modulo 2^16."""
    return tuple(((raw - old + 0x8000) & 0xFFFF) - 0x8000 for raw, old in zip(raw_counts, a.raw_counts))


def time_problem(ticks: int, limits: StateLimits, phase_free: bool = False) -> str | None:
    """Why a time step cannot be genuine, or None. phase_free: any forward step within the gap
    (poll mode, or just after the period changed)."""
    step_s = ticks * TICK_S
    if ticks <= 0:
        return "time did not advance"
    if step_s > MAX_GAP_S:
        return f"time step {step_s:.3f} s beyond {MAX_GAP_S:.3f} s"
    if limits.period_s is None or phase_free:
        return None
    periods = round(step_s / limits.period_s)
    if periods < 1 or abs(step_s - periods * limits.period_s) > PHASE_TOLERANCE * limits.period_s:
        return f"time step {step_s * 1000:.2f} ms is no multiple of the {limits.period_s * 1000:g} ms period"
    return None


def counts_problem(steps, ticks: int, limits: StateLimits) -> str | None:
    """Why encoder steps cannot be genuine over a time step, or None."""
    reach = limits.max_counts_per_s * SPEED_MARGIN * max(ticks, 0) * TICK_S + COUNT_SLACK
    worst = max(abs(s) for s in steps)
    if worst > reach:
        return f"an encoder moved {worst} counts where the wheels reach {reach:.0f}"
    return None


class Timeline:
    """Accepts or rejects each STATE; keeps the unwrapped clock and counts, lost and rejected frames."""

    def __init__(self, limits: StateLimits):
        self.limits = limits
        self.anchor: Point | None = None  # the last accepted frame
        self._chain: list[Point] = []  # rejected frames that agree with each other
        self._phase_free = False
        self.lost_states = 0
        self.rejected: Counter = Counter()  # by reason: time, counts, ack
        self.resyncs = 0
        self.last_resync: str | None = None

    def set_period(self, period_s: float | None) -> None:
        """A new telemetry period: the MCU restarts its schedule, so the next step has any phase."""
        self.limits = StateLimits(period_s, self.limits.max_counts_per_s)
        self._phase_free = True

    def accept(self, state: msg.State, host_s: float, ack_ok: bool) -> Point | None:
        """The frame's place on the timeline, or None when it is rejected (counted by reason)."""
        point = Point(state.time_ticks, tuple(state.encoder_counts), host_s, state.ack_seq)
        if self.anchor is None:
            self.anchor = Point(point.raw_ticks, point.raw_counts, host_s, point.ack, point.raw_ticks,
                                point.raw_counts)
            return self.anchor
        ticks = step_ticks(self.anchor, point.raw_ticks, host_s)
        steps = count_steps(self.anchor, point.raw_counts)
        reason = ("time" if time_problem(ticks, self.limits, self._phase_free) else
                  "counts" if counts_problem(steps, ticks, self.limits) else
                  None if ack_ok else "ack")
        if reason is None:
            if self.limits.period_s is not None and not self._phase_free:
                self.lost_states += max(0, round(ticks * TICK_S / self.limits.period_s) - 1)
            self._phase_free = False
            self._chain.clear()
            self.anchor = self._placed(point, self.anchor, ticks, steps)
            return self.anchor
        self.rejected[reason] += 1
        return self._resync(point, ack_ok)

    @staticmethod
    def _placed(point: Point, before: Point, ticks: int, steps) -> Point:
        return Point(point.raw_ticks, point.raw_counts, point.host_s, point.ack, before.ticks + ticks,
                     tuple(c + s for c, s in zip(before.counts, steps)))

    def _consistent(self, a: Point, b: Point) -> bool:
        ticks = step_ticks(a, b.raw_ticks, b.host_s)
        return (time_problem(ticks, self.limits) is None
                and counts_problem(count_steps(a, b.raw_counts), ticks, self.limits) is None)

    def _resync(self, point: Point, ack_ok: bool) -> Point | None:
        """Grows the chain of mutually consistent rejected frames; takes it up once long enough."""
        if self._chain and self._consistent(self._chain[-1], point) and (ack_ok or point.ack == self._chain[-1].ack):
            self._chain.append(point)
        else:
            self._chain = [point]
        if len(self._chain) < RESYNC_FRAMES:
            return None
        first, anchor = self._chain[0], self.anchor
        ticks = step_ticks(anchor, first.raw_ticks, first.host_s)
        steps = count_steps(anchor, first.raw_counts)
        agrees = abs(ticks * TICK_S - (first.host_s - anchor.host_s)) <= CLOCK_AGREEMENT_S
        if agrees and ticks * TICK_S <= MAX_GAP_S and counts_problem(steps, ticks, self.limits) is None:
            # The same clock, off its phase (a late pass, a period change): nothing is lost.
            self.last_resync = f"MCU clock stepped {ticks * TICK_S * 1000:.1f} ms, off its period; timeline kept"
        else:
            # A new clock (the MCU restarted): the host's clock bridges the gap, no motion is invented.
            ticks = max(1, round((first.host_s - anchor.host_s) / TICK_S))
            steps = (0, 0, 0)
            self.last_resync = "MCU clock restarted; new timeline taken up, counts continue from the last accepted"
        placed = self._placed(first, anchor, ticks, steps)
        for later in self._chain[1:]:
            placed = self._placed(later, placed, step_ticks(placed, later.raw_ticks, later.host_s),
                                  count_steps(placed, later.raw_counts))
        self._chain.clear()
        self._phase_free = False
        self.resyncs += 1
        self.anchor = placed
        return placed
