"""Aggregate statistics of normalised scores, from ``rliable`` (Agarwal et al., 2021), and the verdicts of claims.

Scores of one method are a ``(runs, tasks)`` matrix: one row per seed, one column per dataset.
Point estimates are rliable's metrics (``aggregate_mean``, ``aggregate_iqm``,
``probability_of_improvement``). Intervals are rliable's: 95% percentile intervals of the stratified
bootstrap (runs resampled with replacement within each task; for a comparison each method's runs
independently), but drawn for all resamples at once with numpy. rliable draws them one
resample at a time through arch, about 1 ms each for an aggregate and 20 ms for a probability of
improvement (a scipy Mann-Whitney test per task), i.e. minutes per report at 20,000 resamples; the
vectorised draw takes milliseconds, and ``tests/test_stats.py`` checks its intervals against
rliable's own. A claim "A >= B" is judged on the probability of improvement P(A > B) (the chance
that a run of A on a random dataset beats a run of B there) and its interval:

* **held**: the whole interval is above 0.5;
* **did not hold**: the whole interval is below 0.5;
* **inconclusive**: the interval contains 0.5, i.e. no difference is within the uncertainty.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.stats
from rliable import metrics

Verdict = Literal["held", "did not hold", "inconclusive"]
CONFIDENCE = 0.95
REPS = 20_000
"""Bootstrap resamples (rliable's default is 50,000; at 20,000 the interval ends are stable to about 0.1 point
on the tables here)."""


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95% interval."""

    value: float
    low: float
    high: float

    def text(self, digits: int = 1) -> str:
        """``45.1 [40.2, 50.3]``."""
        return f"{self.value:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


def _check(scores: np.ndarray, name: str) -> np.ndarray:
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim != 2 or scores.shape[0] < 1 or scores.shape[1] < 1:
        raise ValueError(f"{name}: expected a (runs, tasks) score matrix, got shape {scores.shape}")
    if not np.all(np.isfinite(scores)):
        raise ValueError(f"{name}: scores must be finite")
    return scores


def _resample_rows(shape: tuple[int, int], reps: int, seed: int) -> np.ndarray:
    """(reps, runs, tasks) row indices: every task's runs drawn with replacement, independently per task."""
    return np.random.default_rng(seed).integers(0, shape[0], size=(reps, *shape))


def _take(scores: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The resampled matrices (reps, runs, tasks) of ``scores`` at the row indices ``rows``."""
    return np.take_along_axis(scores[None], rows, axis=1)


def _interval(value: float, resampled: np.ndarray) -> Estimate:
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(resampled, [tail, 100 - tail])
    return Estimate(float(value), float(low), float(high))


def _iqm(resampled: np.ndarray) -> np.ndarray:
    """rliable's IQM (the 25% trimmed mean of all runs x tasks) of every resample."""
    return scipy.stats.trim_mean(resampled.reshape(resampled.shape[0], -1), 0.25, axis=1)


STATISTICS: dict[str, tuple[Callable[[np.ndarray], float], Callable[[np.ndarray], np.ndarray]]] = {
    "mean": (metrics.aggregate_mean, lambda r: r.mean(axis=(1, 2))),
    "iqm": (metrics.aggregate_iqm, _iqm),
}
"""name -> (rliable's point estimate on a (runs, tasks) matrix, the same statistic of (reps, runs, tasks) resamples)."""


def aggregate(scores: Mapping[str, np.ndarray], reps: int = REPS, seed: int = 0) -> dict[str, dict[str, Estimate]]:
    """Mean and IQM over runs x tasks of every method, with stratified bootstrap intervals."""
    out = {}
    for name, s in scores.items():
        s = _check(s, name)
        # every method's intervals from the same resample indices: common random numbers, each interval rliable's
        resampled = _take(s, _resample_rows(s.shape, reps, seed))
        out[name] = {stat: _interval(point(s), batch(resampled)) for stat, (point, batch) in STATISTICS.items()}
    return out


def _improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) (ties one half) averaged over tasks, for (..., runs, tasks) stacks of x and y.

    One task at a time: the pairwise differences of all tasks at once take reps x runs^2 x tasks numbers
    (480 MB at 20,000 resamples, 10 seeds and 30 datasets)."""
    per_task = []
    for t in range(x.shape[-1]):
        diff = x[..., :, None, t] - y[..., None, :, t]
        per_task.append(((diff > 0) + 0.5 * (diff == 0)).mean(axis=(-2, -1)))
    return np.mean(per_task, axis=0)


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = REPS, seed: int = 0) -> Estimate:
    """P(X > Y) over tasks (ties count one half), with its stratified bootstrap interval; X and Y score the same
    tasks. As in rliable (its StratifiedIndependentBootstrap), X's and Y's runs are resampled independently."""
    x, y = _check(x, "x"), _check(y, "y")
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y must score the same tasks, got {x.shape[1]} and {y.shape[1]} columns")
    xs = _take(x, _resample_rows(x.shape, reps, seed))
    ys = _take(y, _resample_rows(y.shape, reps, seed + 1))
    return _interval(metrics.probability_of_improvement(x, y), _improvement(xs, ys))


def per_task(scores: np.ndarray, reps: int = REPS, seed: int = 0) -> list[tuple[float, float, Estimate]]:
    """(mean, std over seeds, mean with its bootstrap interval) of every task (column).

    Each task is resampled on its own draw from ``seed``, the one a single-column matrix gets, so a task's interval
    does not depend on which other tasks sit beside it: a report's per-dataset interval is the same number in every
    table that shows it (Table 1's :func:`mean_interval`, the statistics' columns)."""
    scores = _check(scores, "scores")
    out = []
    for t in range(scores.shape[1]):
        column = scores[:, t:t + 1]
        resampled = _take(column, _resample_rows(column.shape, reps, seed)).mean(axis=1)[:, 0]
        out.append((float(column.mean()), float(column.std()), _interval(column.mean(), resampled)))
    return out


def mean_interval(values: Iterable[float], reps: int = REPS, seed: int = 0) -> Estimate:
    """The mean of one task's seeds with its bootstrap interval (:func:`per_task` of a one-column matrix)."""
    (_, _, estimate), = per_task(np.asarray(list(values), dtype=np.float64)[:, None], reps, seed)
    return estimate


def verdict(p_improvement: Estimate) -> Verdict:
    """The claim "A >= B" judged on the interval of P(A > B) (module docstring)."""
    if p_improvement.low > 0.5:
        return "held"
    if p_improvement.high < 0.5:
        return "did not hold"
    return "inconclusive"


def rank_agreement(x: np.ndarray, y: np.ndarray, reps: int = 2_000, seed: int = 0) -> Estimate:
    """Kendall's tau-b between two scores of the same agents, with the 95% percentile interval of the bootstrap
    over agents (pairs resampled with replacement): how well ranking by ``x`` ranks them by ``y``.

    Resamples whose tau is undefined (every resampled ``x`` or ``y`` equal) are left out of the interval. The
    point estimate is scipy's ``kendalltau``; the offline robustness scores are judged with it
    (docs/radius_study.md).
    """
    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    if x.ndim != 1 or x.shape != y.shape or x.size < 3:
        raise ValueError(f"x, y: expected two (agents,) vectors of one length >= 3, got {x.shape} and {y.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("x, y: scores must be finite")
    value = float(scipy.stats.kendalltau(x, y).statistic)
    rows = np.random.default_rng(seed).integers(0, x.size, size=(reps, x.size))
    taus = np.array([scipy.stats.kendalltau(x[r], y[r]).statistic for r in rows])
    return _interval(value, taus[np.isfinite(taus)])
