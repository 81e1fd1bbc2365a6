"""raorl.report.learned: a base algorithm's final score against its data's level, on hand-made scores."""

from __future__ import annotations

from pathlib import Path

import pytest

from raorl.report.learned import DataLevel, Learned, below_data, data_levels, learned, section
from raorl.report.runs import Method, Run
from raorl.report.scores import Score
from raorl.stats import Estimate

REBRAC, RAORL, IQL = Method("rebrac", False), Method("rebrac", True), Method("iql", False)
D = "raorl/hopper/medium-v0"


def score(*values: float) -> Score:
    return Score(dict(enumerate(values)), True, frozenset({(100, 256)}))


@pytest.mark.parametrize(("low", "high", "seeds", "expected"), [
    (30.0, 40.0, 5, "above the data"),
    (20.0, 27.0, 5, "below the data"),
    (20.0, 30.0, 5, "at the data's level"),
    (28.4, 30.0, 5, "at the data's level"),  # an interval that touches the level contains it
    (30.0, 40.0, 1, None),  # one seed: no interval, no standing
    (30.0, 40.0, 2, None),  # two: the interval is their range
    (30.0, 40.0, 3, "above the data"),
])
def test_standing_follows_the_interval(low: float, high: float, seeds: int, expected: str | None) -> None:
    x = Learned(D, REBRAC, 28.4, Estimate((low + high) / 2, low, high), seeds)
    assert x.standing == expected


def test_learned_bootstraps_the_mean_over_seeds_and_skips_the_adversary() -> None:
    scores = {(D, REBRAC): score(20.0, 21.0, 22.0), (D, RAORL): score(90.0, 90.0, 90.0),
              ("raorl/hopper/medium-expert-v0", REBRAC): score(50.0, 50.0, 50.0)}
    results = learned(scores, {D: DataLevel(28.4, 28.4)})  # medium-expert has no recorded level
    assert [(x.dataset, x.method) for x in results] == [(D, REBRAC)]
    (x,) = results
    # a mean of three resampled seeds lies within [20, 22]; the point is the seeds' mean
    assert x.score.value == pytest.approx(21.0) and 20.0 <= x.score.low < 21.0 < x.score.high <= 22.0
    assert x.standing == "below the data" and below_data(results, REBRAC) == (D,) and below_data(results, IQL) == ()


def run(dataset: str, level: float | None, return_mean: float | None = None) -> Run:
    build = None if level is None else (1000, 10, return_mean)
    return Run(Path("r"), dataset, REBRAC, 100, 256, (), data_level=level, data_build=build)


def test_data_levels_take_the_stricter_of_disagreeing_records_and_count_the_builds() -> None:
    levels = data_levels([run(D, 28.4, 900.0), run(D, 28.45, 901.0), run("a", None), run("b", 10.0), run("b", 12.0),
                          run("c", 25.2, 69.9), run("c", 25.2, 70.9), run("c", 25.2, 70.9)])
    assert levels == {D: DataLevel(28.45, 28.4, 2), "b": DataLevel(12.0, 10.0, 2), "c": DataLevel(25.2, 25.2, 2)}
    # levels 0.05 apart are one level; builds that differ only in their episodes still count
    assert [levels[k].text() for k in (D, "b", "c")] == ["28.4 (2 builds)", "12.0 (2 builds: levels 10.0-12.0)",
                                                         "25.2 (2 builds)"]
    assert data_levels([run(D, 28.4, 900.0), run(D, 28.4, 900.0)])[D].text() == "28.4"


def test_section_lists_what_did_not_learn_and_what_was_not_shown_above_the_data() -> None:
    results = [Learned(D, REBRAC, 28.4, Estimate(21.0, 20.0, 22.0), 5),
               Learned(D, IQL, 28.4, Estimate(29.0, 25.0, 33.0), 5)]
    text = "\n".join(section(results, {D: DataLevel(28.4, 26.0, 2)}))
    assert f"| {D} | 28.4 (2 builds: levels 26.0-28.4) | 21.0 [20.0, 22.0] below the data | 29.0 [25.0, 33.0] at the data's level |" in text
    assert f"Below the data, so not learned at this budget: ReBRAC on {D} (21.0 [20.0, 22.0] vs 28.4)." in text
    assert f"Not shown to exceed the data (the interval contains its level): IQL on {D}." in text
    assert section([], {}) == []


def test_section_judges_nothing_before_a_base_has_enough_seeds() -> None:
    one_seed = [Learned(D, REBRAC, 28.4, Estimate(5.0, 5.0, 5.0), 1)]
    text = "\n".join(section(one_seed, {D: DataLevel(28.4, 28.4)}))
    assert f"| {D} | 28.4 | 5.0 (1 seed) |" in text
    assert "No base algorithm has 3 finished seeds on a dataset yet, so none is judged." in text
    assert "ended at or above" not in text and "Not judged yet" not in text
    judged = one_seed + [Learned("b", REBRAC, 10.0, Estimate(30.0, 20.0, 40.0), 3)]
    text = "\n".join(section(judged, {D: DataLevel(28.4, 28.4), "b": DataLevel(10.0, 10.0)}))
    assert "Every base algorithm with enough seeds ended at or above its data's level." in text
    assert text.count("Not judged yet") == 1 and f"Not judged yet (fewer than 3 finished seeds): ReBRAC on {D}." in text
