"""95 % intervals over seeds: Student's t for a controller's mean error, a paired bootstrap for a ratio."""
from __future__ import annotations

import math
import statistics

LEVEL = 0.95
BOOTSTRAP_RESAMPLES = 4000


def mean_interval(values: list[float], level: float = LEVEL) -> tuple[float, float | None, float | None]:
    """(mean, low, high): Student's t interval of the mean of a non-negative figure (low clipped at 0);
    no bounds from fewer than two seeds."""
    from scipy import stats

    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, None, None
    sem = statistics.stdev(values) / math.sqrt(len(values))
    if sem == 0.0:
        return mean, mean, mean
    low, high = stats.t.interval(level, len(values) - 1, loc=mean, scale=sem)
    return mean, max(0.0, float(low)), float(high)  # an error is never below 0: a wide spread is cut there


def ratio_interval(mine: list[float], theirs: list[float], level: float = LEVEL,
                   seed: int = 0) -> tuple[float, float | None, float | None]:
    """(ratio, low, high) of mean(mine) / mean(theirs), the seeds paired (run i of each under the
    same seed's disturbances), by scipy's bias-corrected bootstrap over the seeds."""
    import numpy as np
    from scipy import stats

    if len(mine) != len(theirs) or not mine:
        raise ValueError("the ratio's two sides need the same seeds")
    ratio = statistics.fmean(mine) / statistics.fmean(theirs)
    if len(mine) < 2:
        return ratio, None, None
    a, b = np.asarray(mine, float), np.asarray(theirs, float)
    if np.all(a == a[0]) and np.all(b == b[0]):
        return ratio, ratio, ratio
    for method in ("BCa", "percentile"):  # BCa degenerates on near-constant samples; then the percentiles
        result = stats.bootstrap((a, b), _ratio_of_means, paired=True, vectorized=True, confidence_level=level,
                                 n_resamples=BOOTSTRAP_RESAMPLES, method=method,
                                 random_state=np.random.default_rng(seed))
        low, high = result.confidence_interval
        if math.isfinite(low) and math.isfinite(high):
            break
    return ratio, float(low), float(high)


def _ratio_of_means(x, y, axis=-1):
    return x.mean(axis=axis) / y.mean(axis=axis)
