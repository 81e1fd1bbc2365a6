"""raorl.stats: aggregates on hand-made score tables with known answers, intervals against rliable's own; claim verdicts."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from raorl.stats import Estimate, aggregate, mean_interval, per_task, probability_of_improvement, verdict


def test_mean_and_iqm_of_a_known_table() -> None:
    # 4 seeds x 2 tasks; pooled values 1..8: mean 4.5, IQM = mean of the middle half (3, 4, 5, 6) = 4.5;
    # with an outlier the IQM ignores it and the mean does not
    table = np.array([[1.0, 5.0], [2.0, 6.0], [3.0, 7.0], [4.0, 8.0]])
    outlier = table.copy()
    outlier[3, 1] = 80.0
    est = aggregate({"a": table, "b": outlier}, reps=2000)
    assert est["a"]["mean"].value == pytest.approx(4.5) and est["a"]["iqm"].value == pytest.approx(4.5)
    assert est["b"]["mean"].value == pytest.approx(13.5) and est["b"]["iqm"].value == pytest.approx(4.5)
    for stat in ("mean", "iqm"):
        e = est["a"][stat]
        assert e.low < e.value < e.high
    # resampling seeds within each task: the mean's interval cannot leave the range of task means (2.5, 6.5)
    assert 2.5 <= est["a"]["mean"].low and est["a"]["mean"].high <= 6.5


def test_constant_scores_have_a_point_interval() -> None:
    est = aggregate({"c": np.full((5, 3), 42.0)}, reps=500)["c"]["mean"]
    assert (est.value, est.low, est.high) == (42.0, 42.0, 42.0)


def test_probability_of_improvement() -> None:
    better = np.full((5, 2), 10.0) + np.arange(5)[:, None]
    worse = better - 100.0
    p = probability_of_improvement(better, worse, reps=500)
    assert (p.value, p.low, p.high) == (1.0, 1.0, 1.0)
    same = probability_of_improvement(better, better, reps=500)
    assert same.value == pytest.approx(0.5)  # ties count one half
    # task 1: X always wins, task 2: X always loses -> 0.5 on average
    x = np.array([[1.0, 0.0]] * 4)
    y = np.array([[0.0, 1.0]] * 4)
    assert probability_of_improvement(x, y, reps=500).value == pytest.approx(0.5)
    with pytest.raises(ValueError, match="same tasks"):
        probability_of_improvement(x, y[:, :1], reps=10)


def test_per_task_mean_std_interval() -> None:
    table = np.array([[1.0, 5.0], [3.0, 5.0]])
    (m0, s0, e0), (m1, s1, e1) = per_task(table, reps=500)
    assert (m0, s0, m1, s1) == (2.0, 1.0, 5.0, 0.0)
    assert e0.low >= 1.0 and e0.high <= 3.0 and (e1.low, e1.high) == (5.0, 5.0)


def test_a_tasks_interval_does_not_depend_on_the_tasks_beside_it() -> None:
    """Table 1 shows a dataset's interval from its seeds alone (mean_interval), the statistics from the comparison's
    matrix (per_task): the same seeds must give the same interval in both."""
    rng = np.random.default_rng(3)
    table = rng.uniform(0.0, 100.0, size=(5, 3))
    for t, (_, _, estimate) in enumerate(per_task(table, reps=2000)):
        assert estimate == mean_interval(table[:, t], reps=2000)
    assert per_task(table[:, 1:], reps=2000)[0] == per_task(table, reps=2000)[1]


@pytest.mark.parametrize(
    ("interval", "expected"),
    [((0.7, 0.55, 0.85), "held"), ((0.3, 0.1, 0.45), "did not hold"), ((0.6, 0.45, 0.75), "inconclusive"),
     ((0.5, 0.5, 0.5), "inconclusive"), ((0.52, 0.5, 0.6), "inconclusive")],
)
def test_verdict(interval: tuple[float, float, float], expected: str) -> None:
    assert verdict(Estimate(*interval)) == expected


def test_bad_tables_are_named() -> None:
    with pytest.raises(ValueError, match="a: expected a \\(runs, tasks\\)"):
        aggregate({"a": np.zeros(3)})
    with pytest.raises(ValueError, match="finite"):
        aggregate({"a": np.array([[np.nan]])})


def test_intervals_match_rliables_own_bootstrap() -> None:
    # rliable resamples through arch one draw at a time (and from numpy's global generator); ours draws every
    # resample at once: same estimator, so the interval ends agree up to bootstrap noise
    from rliable import library as rly
    from rliable import metrics

    rng = np.random.default_rng(3)
    x = rng.normal(50.0, 10.0, size=(5, 3))
    y = x + rng.normal(2.0, 8.0, size=(5, 3))
    np.random.seed(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, agg = rly.get_interval_estimates({"x": x}, lambda s: np.array([metrics.aggregate_mean(s), metrics.aggregate_iqm(s)]),
                                            reps=4000)
        _, poi = rly.get_interval_estimates({"p": (x, y)}, metrics.probability_of_improvement, reps=1000)
    ours = aggregate({"x": x}, reps=20_000)["x"]
    spread = x.max() - x.min()
    for i, stat in enumerate(("mean", "iqm")):
        assert ours[stat].low == pytest.approx(agg["x"][0, i], abs=0.04 * spread)
        assert ours[stat].high == pytest.approx(agg["x"][1, i], abs=0.04 * spread)
    p = probability_of_improvement(x, y, reps=20_000)
    assert p.low == pytest.approx(float(poi["p"][0].squeeze()), abs=0.05)
    assert p.high == pytest.approx(float(poi["p"][1].squeeze()), abs=0.05)


def test_probability_of_improvement_allows_different_run_counts() -> None:
    # independent resampling, as rliable's StratifiedIndependentBootstrap: 3 runs of X against 5 of Y
    p = probability_of_improvement(np.full((3, 2), 2.0), np.ones((5, 2)), reps=200)
    assert (p.value, p.low, p.high) == (1.0, 1.0, 1.0)
