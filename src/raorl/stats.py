"""Aggregate statistics of normalised scores, from ``rliable`` (Agarwal et al., 2021), and the verdicts of claims.

Scores of one method are a ``(runs, tasks)`` matrix: one row per seed, one column per dataset.
Intervals are 95% stratified bootstrap intervals (resampling seeds within each dataset), as rliable
computes them. A claim "A >= B" is judged on the probability of improvement P(A > B) (the chance
that a run of A on a random dataset beats a run of B there) and its interval:

* **held**: the whole interval is above 0.5;
* **did not hold**: the whole interval is below 0.5;
* **inconclusive**: the interval contains 0.5, i.e. no difference is within the uncertainty.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Literal

import contextlib
import warnings

import numpy as np

Verdict = Literal["held", "did not hold", "inconclusive"]
CONFIDENCE = 0.95
REPS = 20_000
"""Bootstrap resamples (rliable's default is 50,000; 20,000 keeps the report fast and the interval
ends stable to about 0.1 point on the tables here)."""


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95% interval."""

    value: float
    low: float
    high: float

    def contains(self, x: float) -> bool:
        return self.low <= x <= self.high


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """rliable hands arch a RandomState, which arch 7 deprecates with a FutureWarning on every call."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        yield


def _check(scores: np.ndarray, name: str) -> np.ndarray:
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim != 2 or scores.shape[0] < 1 or scores.shape[1] < 1:
        raise ValueError(f"{name}: expected a (runs, tasks) score matrix, got shape {scores.shape}")
    if not np.all(np.isfinite(scores)):
        raise ValueError(f"{name}: scores must be finite")
    return scores


def aggregate(scores: Mapping[str, np.ndarray], reps: int = REPS, seed: int = 0) -> dict[str, dict[str, Estimate]]:
    """Mean and IQM over runs x tasks of every method, with stratified bootstrap intervals."""
    from rliable import library as rly
    from rliable import metrics

    data = {name: _check(s, name) for name, s in scores.items()}

    def both(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])

    with _quiet():
        point, interval = rly.get_interval_estimates(data, both, reps=reps, confidence_interval_size=CONFIDENCE,
                                                     random_state=np.random.RandomState(seed))
    return {name: {stat: Estimate(float(point[name][i]), float(interval[name][0, i]), float(interval[name][1, i]))
                   for i, stat in enumerate(("mean", "iqm"))} for name in data}


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = REPS, seed: int = 0) -> Estimate:
    """P(X > Y) over tasks (ties count one half), with its stratified bootstrap interval; X and Y have the same tasks."""
    from rliable import library as rly
    from rliable import metrics

    x, y = _check(x, "x"), _check(y, "y")
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y must score the same tasks, got {x.shape[1]} and {y.shape[1]} columns")
    with _quiet():
        point, interval = rly.get_interval_estimates({"p": (x, y)}, metrics.probability_of_improvement, reps=reps,
                                                     confidence_interval_size=CONFIDENCE,
                                                     random_state=np.random.RandomState(seed))
    return Estimate(float(point["p"]), float(interval["p"][0].squeeze()), float(interval["p"][1].squeeze()))


def per_task(scores: np.ndarray, reps: int = REPS, seed: int = 0) -> list[tuple[float, float, Estimate]]:
    """(mean, std over seeds, mean with its bootstrap interval) of every task (column)."""
    scores = _check(scores, "scores")
    out = []
    for t in range(scores.shape[1]):
        est = aggregate({"t": scores[:, t:t + 1]}, reps, seed)["t"]["mean"]
        out.append((float(scores[:, t].mean()), float(scores[:, t].std()), est))
    return out


def verdict(p_improvement: Estimate) -> Verdict:
    """The claim "A >= B" judged on the interval of P(A > B) (module docstring)."""
    if p_improvement.low > 0.5:
        return "held"
    if p_improvement.high < 0.5:
        return "did not hold"
    return "inconclusive"
