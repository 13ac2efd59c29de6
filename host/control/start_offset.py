"""Where within its first count each encoder started: a sub-count zero, fitted to the counts once the wheels turn.

Odometry takes the first reading as each wheel's zero, but a wheel at rest lies anywhere within
a count, and a noisy encoder's first reading may be a count off. The heading is a sum of the
three wheels' counts, so that error stays in it for the whole run: one count of one wheel is
5.5 mrad, 2.2 cm sideways over 4 m. Once a wheel turns, its counts step through every phase, and
the staircase's midline is the wheel's travel less half a count: the midline's value while the
wheel still stood is the zero that leaves no bias (a noisy encoder's readings at rest average to it
too; a noiseless one at rest reads its floor, which pulls the fit towards the first reading: the
fit then gains less, tests/test_start_offset.py). So once a wheel has moved off, each wheel's
counts from shortly before until `window_s` later are fitted with

    c(t) = b + A tau^2 + B tau^3,   tau = max(0, t - t_on)

(at rest until t_on, then moving off smoothly: no velocity step), t_on searched on a grid, and b
is the zero. A polynomial through the start, without t_on, is biased by the kink where motion
begins. Written here because no library fits a change point with a least-squares tail; the
search is one batched solve of the normal equations (numpy), done once.
"""
from __future__ import annotations

import numpy as np

from host.kinematics import count_delta

MOVED_COUNTS = 3  # a wheel this far from its first reading has started to move (beyond any jitter)
ONSET_SPAN_S = 0.3  # the wheels started at most this long before that (0.01 s grid)
REST_KEPT_S = 0.3  # and of the time at rest before the onset, this much is fitted
ONSET_STEP_S = 0.01
MAX_SHIFT_COUNTS = 1.5  # a larger answer means the fit does not describe the start: ignored


class StartOffset:
    """Collects the counts from the first reading until the wheels have turned for window_s, then
    fits each wheel's zero once. However long the robot stands first (a route being planned),
    only the time around its moving off is kept and searched for the onset."""

    def __init__(self, window_s: float):
        self.window_s = window_s
        self._t: list[float] = []
        self._counts: list[tuple[int, int, int]] = []
        self.shift_counts: tuple[float, float, float] | None = None  # zero minus first reading, per wheel
        self.done = window_s <= 0.0
        self._first: tuple[int, int, int] | None = None
        self._t_moved: float | None = None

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
        t, c = np.array(self._t), np.array(self._counts, dtype=float)
        grid = np.arange(max(t[0], self._t_moved - ONSET_SPAN_S), self._t_moved + ONSET_STEP_S / 2, ONSET_STEP_S)
        # Plain floats: numpy scalars would slow every later step of the observers that use them.
        shift = [float(fitted_zero(t, c[:, i], grid)) for i in range(3)]
        self.shift_counts = tuple(s if abs(s) <= MAX_SHIFT_COUNTS else 0.0 for s in shift)
        return True


def fitted_zero(t: np.ndarray, counts: np.ndarray, onsets: np.ndarray) -> float:
    """b of the best least-squares fit of counts = b + A tau^2 + B tau^3, tau = max(0, t - t_on),
    over the onsets t_on given."""
    tau = np.maximum(0.0, t[None, :] - onsets[:, None])                # (onsets, samples)
    x = np.stack([np.ones_like(tau), tau ** 2, tau ** 3], axis=2)      # (onsets, samples, 3)
    xtx = np.einsum("gsi,gsj->gij", x, x) + 1e-12 * np.eye(3)
    xty = np.einsum("gsi,s->gi", x, counts)
    coef = np.linalg.solve(xtx, xty[..., None])[..., 0]
    sse = np.sum((np.einsum("gsi,gi->gs", x, coef) - counts[None, :]) ** 2, axis=1)
    return float(coef[int(np.argmin(sse)), 0])
