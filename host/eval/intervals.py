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


def ratio_interval(mine: list[float], *baselines: list[float], level: float = LEVEL,
                   seed: int = 0) -> tuple[float, float | None, float | None]:
    """(ratio, low, high) of mean(mine) over the least of the baselines' means, the seeds paired
    (run i of each under the same seed's disturbances), by scipy's bias-corrected bootstrap over
    the seeds; each resample takes its own least baseline, so the interval carries the choice."""
    import numpy as np
    from scipy import stats

    if not baselines or not mine or any(len(b) != len(mine) for b in baselines):
        raise ValueError("the ratio needs one or more baselines with the same seeds as it")
    ratio = statistics.fmean(mine) / min(statistics.fmean(b) for b in baselines)
    if len(mine) < 2:
        return ratio, None, None
    samples = tuple(np.asarray(x, float) for x in (mine, *baselines))
    if all(np.all(x == x[0]) for x in samples):
        return ratio, ratio, ratio
    for method in ("BCa", "percentile"):  # BCa degenerates on near-constant samples; then the percentiles
        result = stats.bootstrap(samples, _ratio_to_least, paired=True, vectorized=True, confidence_level=level,
                                 n_resamples=BOOTSTRAP_RESAMPLES, method=method,
                                 random_state=np.random.default_rng(seed))
        low, high = result.confidence_interval
        if math.isfinite(low) and math.isfinite(high):
            break
    return ratio, float(low), float(high)


def _ratio_to_least(mine, *baselines, axis=-1):
    import numpy as np

    least = np.min(np.stack([b.mean(axis=axis) for b in baselines]), axis=0)
    return mine.mean(axis=axis) / least
