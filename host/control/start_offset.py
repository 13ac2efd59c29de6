"""Where within its first count each encoder started: a sub-count zero, fitted to the counts once the wheels turn.

Odometry takes the first reading as each wheel's zero, but a wheel at rest lies anywhere within
a count, and a noisy encoder's first reading may be a count off. The heading is a sum of the
three wheels' counts, so that error stays in it for the whole run: one count of one wheel is
5.5 mrad, 2.2 cm sideways over 4 m. Once a wheel turns, its counts step through every phase, and
the staircase's midline is the wheel's travel less half a count: the midline's value while the
wheel still stood is the zero that leaves no bias (a noisy encoder's readings at rest average to it
too; a noiseless one at rest reads its floor, which pulls the fit towards the first reading: the
fit then gains less, tests/test_start_offset.py). So once a wheel has moved off, each wheel's
counts from shortly before until `window_s` later are fitted, by least squares, with the motion
the commands asked for:

    c(t) = b + g P(t - d) + h Q(t - d)

P is the travel of the nominal motor (a first-order lag) under the commanded speeds, Q the same
under their signs; g takes up a motor stronger or weaker than its model, h a dead zone wider or
narrower, and the delay d, one for the three wheels, is searched on a grid. b is the zero. On the
paper's two-obstacle run (12 seeds) its error is 0.21 count RMS nominal and 0.15 under the
combined disturbances, against 0.29 and 0.17 for a polynomial moving off at a searched onset,

    c(t) = b + A tau^2 + B tau^3,   tau = max(0, t - t_on),

which is what is fitted where no commands are given (the polynomial cannot follow the weave's
turns of the first half second). Written here because no library fits a searched delay or
change point with a least-squares tail; each search is one batched solve of the normal
equations (numpy), done once.
"""
from __future__ import annotations

import time

import numpy as np
from scipy.signal import lfilter

from host.kinematics import count_delta

MOVED_COUNTS = 3  # a wheel this far from its first reading has started to move (beyond any jitter)
ONSET_SPAN_S = 0.3  # the wheels started at most this long before that (0.01 s grid)
REST_KEPT_S = 0.3  # and of the time at rest before the onset, this much is fitted
ONSET_STEP_S = 0.01
DELAY_STEP_S = 0.005  # the commands' delay is searched in these steps
# and up to this (or prediction.max_delay_s, if less): the round trip under the evaluation's
# 60 +- 20 ms each way is 0.14-0.16 s; the fits chose at most 0.165 s. It bounds the fit's cost.
MAX_COMMAND_DELAY_S = 0.3
COMMAND_GRID_S = 0.0025  # the commanded travel is integrated on this grid
MAX_FITTED_SAMPLES = 200  # a faster telemetry than 15 ms is thinned to this many: the cost stays bounded
MAX_SHIFT_COUNTS = 1.5  # a larger answer means the fit does not describe the start: ignored


class StartOffset:
    """Collects the counts from the first reading until the wheels have turned for window_s, and
    the commands given meanwhile (`commanded`; without them, or without time_constant_s, the
    polynomial is fitted), then fits each wheel's zero once. However long the robot stands first
    (a route being planned), only the time around its moving off is kept."""

    def __init__(self, window_s: float, time_constant_s: float | None = None, max_delay_s: float = 0.5):
        self.window_s = window_s
        self.time_constant_s = time_constant_s
        self.delays_s = np.arange(0.0, min(max_delay_s, MAX_COMMAND_DELAY_S) + DELAY_STEP_S / 2, DELAY_STEP_S)
        self._cmd_t: list[float] = []
        self._cmd: list[tuple[float, float, float]] = []
        self._t: list[float] = []
        self._counts: list[tuple[int, int, int]] = []
        self.shift_counts: tuple[float, float, float] | None = None  # zero minus first reading, per wheel
        self.fit_us: float | None = None  # what the fit cost, in the one cycle that made it
        self.done = window_s <= 0.0
        self._first: tuple[int, int, int] | None = None
        self._t_moved: float | None = None

    def commanded(self, t_s: float, wheel_counts_s) -> None:
        """The wheel speeds (counts/s, by the nominal motor map) of the command computed from the
        sample of t_s: with them the fit follows the wheels' motion as commanded."""
        if self.done or self.time_constant_s is None:
            return
        self._cmd_t.append(float(t_s))
        self._cmd.append(tuple(float(v) for v in wheel_counts_s))
        # At rest for long, the commands that can no longer reach the window are dropped; the one
        # held at its start stays.
        while len(self._cmd_t) > 1 and self._t and self._cmd_t[1] < self._t[0] - self.delays_s[-1]:
            del self._cmd_t[0], self._cmd[0]

    def add(self, t_s: float, counts) -> bool:
        """Takes a sample (t_s from the first); True once, when the window is complete and the
        shift is known (shift_counts, possibly all zero)."""
        if self.done:
            return False
        t_s = float(t_s)
        counts = tuple(int(c) for c in counts)
        # Counted from the first reading, across the MCU counters' wrap.
        self._first = self._first or counts
        relative = tuple(count_delta(c, f) for c, f in zip(counts, self._first))
        self._t.append(t_s)
        self._counts.append(relative)
        if self._t_moved is None:
            if max(abs(c) for c in relative) < MOVED_COUNTS:
                while self._t[0] < t_s - ONSET_SPAN_S - REST_KEPT_S:
                    del self._t[0], self._counts[0]
                return False
            self._t_moved = t_s
        if t_s < self._t_moved + self.window_s:
            return False
        self.done = True
        start = time.perf_counter()
        self.shift_counts = self.fit(use_commands=bool(self._cmd))
        self.fit_us = (time.perf_counter() - start) * 1e6
        return True

    def fit(self, use_commands: bool) -> tuple[float, float, float]:
        """Each wheel's zero less its first reading from what was kept: by the commanded motion
        or by the polynomial (both offered for comparison; `add` takes the first it can)."""
        t, c = np.array(self._t), np.array(self._counts, dtype=float)
        if len(t) > MAX_FITTED_SAMPLES:
            keep = np.unique(np.linspace(0, len(t) - 1, MAX_FITTED_SAMPLES).astype(int))
            t, c = t[keep], c[keep]
        if use_commands:
            shift = commanded_zero(t, c, np.array(self._cmd_t), np.array(self._cmd), self.time_constant_s,
                                   self.delays_s)
        else:
            grid = np.arange(max(t[0], self._t_moved - ONSET_SPAN_S), self._t_moved + ONSET_STEP_S / 2, ONSET_STEP_S)
            shift = [fitted_zero(t, c[:, i], grid) for i in range(3)]
        # Plain floats: numpy scalars would slow every later step of the observers that use them.
        return tuple(float(s) if abs(s) <= MAX_SHIFT_COUNTS else 0.0 for s in shift)


def fitted_zero(t: np.ndarray, counts: np.ndarray, onsets: np.ndarray) -> float:
    """b of the best least-squares fit of counts = b + A tau^2 + B tau^3, tau = max(0, t - t_on),
    over the onsets t_on given."""
    intercepts, sse = _best_fits(_polynomial_columns(t, onsets), counts)
    return float(intercepts[int(np.argmin(sse))])


def commanded_zero(t: np.ndarray, counts: np.ndarray, cmd_t: np.ndarray, cmd_counts_s: np.ndarray,
                   time_constant_s: float, delays_s: np.ndarray) -> np.ndarray:
    """Each wheel's b of the least-squares fits of counts[:, i] = b + g P(t - d) + h Q(t - d), P the
    travel of a first-order lag (time_constant_s) driven by the wheel's commanded speeds
    cmd_counts_s[:, i], each held from its cmd_t, and Q the same for their signs: g takes up a
    motor gain other than the nominal map's, h a dead zone wider or narrower than it. The delay d
    is the one of delays_s that fits the three wheels best together: one link carries them all
    (fitted per wheel, d traded off against h, 15 to 165 ms on one run)."""
    step = COMMAND_GRID_S
    grid = np.arange(cmd_t[0], t[-1] + step, step)
    held = cmd_counts_s[np.searchsorted(cmd_t, grid, side="right") - 1]   # (grid, wheels); the grid starts at cmd_t[0]
    alpha = 1.0 - np.exp(-step / time_constant_s)
    at = (t[None, :] - delays_s[:, None]).ravel()
    sse = np.zeros(len(delays_s))
    intercepts = []
    for wheel in range(counts.shape[1]):
        columns = []
        for u in (held[:, wheel], np.sign(held[:, wheel])):
            # The exact lag of a command held over each step, its travel by the trapezoid; at rest
            # before the first command, so a delayed input's travel is this one delayed: made once
            # and read at t - d for every delay.
            speed = lfilter([0.0, alpha], [1.0, alpha - 1.0], u)
            travel = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]))]) * step
            columns.append(np.interp(at, grid, travel, left=0.0).reshape(len(delays_s), len(t)))
        x = np.stack([np.ones_like(columns[0]), *columns], axis=2)                       # (delays, samples, 3)
        b, wheel_sse = _best_fits(x, counts[:, wheel])
        intercepts.append(b)
        sse += wheel_sse
    return np.array(intercepts)[:, int(np.argmin(sse))]


def _polynomial_columns(t: np.ndarray, onsets: np.ndarray) -> np.ndarray:
    tau = np.maximum(0.0, t[None, :] - onsets[:, None])                # (onsets, samples)
    return np.stack([np.ones_like(tau), tau ** 2, tau ** 3], axis=2)   # (onsets, samples, 3)


def _best_fits(x: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The intercepts and the residual sums of squares of a batch of least-squares fits."""
    xtx = np.einsum("gsi,gsj->gij", x, x) + 1e-9 * np.eye(x.shape[2])
    xty = np.einsum("gsi,s->gi", x, counts)
    coef = np.linalg.solve(xtx, xty[..., None])[..., 0]
    sse = np.sum((np.einsum("gsi,gi->gs", x, coef) - counts[None, :]) ** 2, axis=1)
    return coef[:, 0], sse
