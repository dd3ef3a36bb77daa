"""Interval estimates for the leaderboard: mean and IQM with percentile-bootstrap intervals.

Following Agarwal et al., "Deep RL at the Edge of the Statistical Precipice" (NeurIPS 2021) and
their rliable library (google-research/rliable): report a point estimate with a 95 %
stratified-bootstrap confidence interval, and prefer the interquartile mean (IQM) where a few
outlying episodes would dominate the mean. Strata are the groups that must keep their size in
every resample — the evaluation seeds of one task, or the matches of one pairing.

rliable itself pulls in arch, pandas and seaborn for what is here about forty lines of numpy, so
we keep our own; the test suite checks it against the closed-form cases.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Interval", "bootstrap_interval", "iqm", "mean"]

DEFAULT_REPS = 2000
DEFAULT_CONFIDENCE = 0.95


def mean(values: np.ndarray) -> float:
    return float(np.mean(values))


def iqm(values: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50 % of the sorted values.

    With n values the lowest and highest n/4 are dropped; fractional ends are weighted, so that
    the statistic is continuous in the data (the same definition as scipy's trim_mean(0.25)
    when n is a multiple of 4).
    """
    x = np.sort(np.asarray(values, dtype=float).ravel())
    n = x.size
    if n == 0:
        raise ValueError("iqm of an empty sample")
    if n < 4:
        return float(np.mean(x))
    cut = n / 4.0
    weights = np.ones(n)
    whole = int(np.floor(cut))
    frac = cut - whole
    weights[:whole] = 0.0
    weights[n - whole:] = 0.0
    if frac > 0:
        weights[whole] -= frac
        weights[n - whole - 1] -= frac
    return float(np.sum(weights * x) / np.sum(weights))


@dataclass(frozen=True)
class Interval:
    """A point estimate with its confidence interval."""

    estimate: float
    low: float
    high: float
    n: int

    def as_dict(self) -> dict[str, float]:
        return {"estimate": self.estimate, "low": self.low, "high": self.high, "n": self.n}

    def format(self, digits: int = 3) -> str:
        if not np.isfinite(self.estimate):
            return "n/a"
        return f"{self.estimate:.{digits}g} [{self.low:.{digits}g}, {self.high:.{digits}g}]"


def bootstrap_interval(
    values: Sequence[float] | np.ndarray,
    statistic: Callable[[np.ndarray], float] = mean,
    strata: Sequence[int] | np.ndarray | None = None,
    reps: int = DEFAULT_REPS,
    confidence: float = DEFAULT_CONFIDENCE,
    seed: int = 0,
) -> Interval:
    """Percentile bootstrap of ``statistic`` over ``values``, resampling within each stratum.

    Non-finite values are dropped first (an episode that never settled has no settle time). With
    fewer than two values the interval collapses onto the estimate.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray(values, dtype=float).ravel()
    groups = np.zeros(x.size, dtype=int) if strata is None else np.asarray(strata).ravel()
    if groups.size != x.size:
        raise ValueError(f"strata has {groups.size} entries for {x.size} values")
    keep = np.isfinite(x)
    x, groups = x[keep], groups[keep]
    if x.size == 0:
        nan = float("nan")
        return Interval(nan, nan, nan, 0)
    estimate = statistic(x)
    if x.size < 2:
        return Interval(estimate, estimate, estimate, int(x.size))
    rng = np.random.default_rng(seed)
    members = [np.flatnonzero(groups == g) for g in np.unique(groups)]
    resampled = np.empty(reps)
    for r in range(reps):
        index = np.concatenate([m[rng.integers(0, m.size, m.size)] for m in members])
        resampled[r] = statistic(x[index])
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(resampled, [alpha, 1.0 - alpha])
    return Interval(float(estimate), float(low), float(high), int(x.size))
