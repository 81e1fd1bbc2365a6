"""raorl.report.radius_advice: the radius study's few README lines, from readings whose verdicts are set by hand,
and the README block `raorl report --part radius-advice` writes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from raorl.report import make_report
from raorl.report.learned import DataLevel, Standing
from raorl.report.radius import DatasetReading, Reading
from raorl.report.radius_advice import advice, dataset_advice, sort_variants
from raorl.report.runs import Method
from raorl.stats import Estimate
from tests.report.test_radius import variant

BASE = Method("rebrac", False)
DROP = "critic's value drop / |Q|"


def est(value: float, half: float = 1.0) -> Estimate:
    return Estimate(value, value - half, value + half)


def reading(eps: float, clean: float, area: float, p_drop: float, p_area: float,
            standing: Standing = "above the data", p_clean: float | None = None) -> Reading:
    """A variant whose intervals are +-0.1 around the given probabilities: above 0.5 holds, below does not."""
    return Reading(Method("rebrac", True, eps=eps, eps_unit="state_std"), 5, est(clean), standing,
                   {"min_q": est(area)}, p_drop=est(p_drop, 0.1),
                   drop_verdict="held" if p_drop > 0.6 else "did not hold" if p_drop < 0.4 else "inconclusive",
                   cost=est(90.0 - clean), p_clean=None if p_clean is None else est(p_clean, 0.1),
                   p_area=est(p_area, 0.1))


def study(*variants: Reading, base_final: tuple[float, int] | None = (90.0, 5),
          taus: dict[str, tuple[Estimate, int]] | None = None) -> DatasetReading:
    base = Reading(BASE, 5, est(90.0), "above the data", {"min_q": est(50.0)})
    best = max(variants, key=lambda v: v.areas["min_q"].value).method
    return DatasetReading("raorl/walker2d/medium-expert-v0", (60_000,), DataLevel(57.1, 1), base, variants, best,
                          taus or {}, base_final)


def test_a_radius_helps_only_where_it_drops_less_scores_more_and_has_learned() -> None:
    helped = reading(0.01, 88.0, 60.0, 0.9, 0.9)
    lower = reading(0.1, 70.0, 45.0, 0.9, 0.1)        # drops less from a lower clean score: no gain under attack
    cautious = reading(0.3, 30.0, 28.0, 0.9, 0.1, standing="below the data")
    worse = reading(0.03, 89.0, 40.0, 0.2, 0.2)
    verdicts = sort_variants(study(helped, lower, cautious, worse))
    assert verdicts is not None
    assert (verdicts.helped, verdicts.lower, verdicts.cautious, verdicts.worse) == (
        (helped,), (lower,), (cautious,), (worse,))
    assert verdicts.pick == helped
    line = dataset_advice(study(helped, lower, cautious, worse))
    assert line.startswith("- **raorl/walker2d/medium-expert-v0** (60,000 updates, 5 seeds each): train with "
                           "RAORL (eps=0.01 std): ")
    assert "min-Q area 60.0 [59.0, 61.0] against ReBRAC's 50.0 [49.0, 51.0]" in line
    assert "at a clean cost of 2.0 [1.0, 3.0]" in line
    assert "RAORL (eps=0.1 std) dropped less from a lower clean score" in line
    assert "RAORL (eps=0.3 std) dropped less only with its clean score below the data's (over-caution)" in line
    assert line.endswith("RAORL (eps=0.03 std) degraded more than ReBRAC.")


def test_none_helped_names_the_best_area_and_the_short_line_says_so() -> None:
    inconclusive = reading(0.01, 88.0, 49.0, 0.5, 0.5)
    lower = reading(0.1, 70.0, 45.0, 0.9, 0.1)
    taus = {DROP: (Estimate(0.3, 0.1, 0.5), 25)}
    lines = advice([study(inconclusive, lower, taus=taus)], "[r](r)")
    line = next(ln for ln in lines if ln.startswith("- **raorl/"))
    assert "none helped" in line and "the best min-Q area, RAORL (eps=0.01 std)'s 49.0 [48.0, 50.0]" in line
    # one dataset whose tau's interval is above 0: the score is recommended there (the rule: every dataset)
    assert f"- **Choosing eps without a simulator** (`raorl offline-robustness`): {DROP} ranks the agents' " \
           "min-Q robustness on every dataset." in lines
    assert lines[-2].startswith("- **In short**: no radius helped on any dataset judged")


def test_a_radius_that_scores_more_from_a_higher_start_without_dropping_less_is_named_stronger() -> None:
    # ReBRAC: clean 90, area 50. Clean 99 and area 60 (both above ReBRAC's), a drop as large or larger
    stronger = reading(0.03, 99.0, 60.0, 0.2, 0.9, p_clean=0.9)
    even = reading(0.05, 92.0, 58.0, 0.5, 0.9)                       # drop inconclusive, clean not shown higher
    higher_but_worse = reading(0.01, 97.0, 52.0, 0.2, 0.5, p_clean=0.9)   # area not shown higher: only worse
    below = reading(0.3, 40.0, 55.0, 0.2, 0.9, standing="below the data")  # has not learned: never stronger
    verdicts = sort_variants(study(stronger, even, higher_but_worse, below))
    assert verdicts is not None and verdicts.pick is None
    assert verdicts.stronger == (stronger, even)
    assert verdicts.worse == (higher_but_worse, below)
    line = dataset_advice(study(stronger, even, higher_but_worse, below))
    assert line.count("none helped") == 1
    # the best area's clean score is 9 above ReBRAC's: a cost of -9 reads as the gain it is
    assert ("the best min-Q area, RAORL (eps=0.03 std)'s 60.0 [59.0, 61.0], against ReBRAC's 50.0 [49.0, 51.0], "
            "with a clean score 9.0 [8.0, 10.0] above ReBRAC's.") in line
    assert ("RAORL (eps=0.03 std) scored more than ReBRAC under the min-Q attack (min-Q area 60.0 [59.0, 61.0] "
            "against 50.0 [49.0, 51.0]; P(area > ReBRAC's) 0.90 [0.80, 1.00]) from a higher clean score (99.0 "
            "[98.0, 100.0] against ReBRAC's 90.0 [89.0, 91.0]), degrading more: a stronger policy, not a more robust "
            "one.") in line
    assert ("RAORL (eps=0.05 std) scored more than ReBRAC under the min-Q attack (min-Q area 58.0 [57.0, 59.0] "
            "against 50.0 [49.0, 51.0]; P(area > ReBRAC's) 0.90 [0.80, 1.00]), without degrading less") in line
    assert ("RAORL (eps=0.01 std) degraded more than ReBRAC from a higher clean score (97.0 [96.0, 98.0] against "
            "ReBRAC's 90.0 [89.0, 91.0]).") in line
    assert line.endswith("RAORL (eps=0.3 std) degraded more than ReBRAC.")
    short = advice([study(stronger, higher_but_worse)], "x")[-2]
    assert short.startswith("- **In short**: no radius helped on any dataset judged")
    assert short.endswith("; RAORL (eps=0.03 std) scored more than ReBRAC under the attack on "
                          "raorl/walker2d/medium-expert-v0, without degrading less (a stronger policy, not a more "
                          "robust one).")


def test_nothing_is_judged_where_rebrac_has_not_learned_or_seeds_are_missing() -> None:
    v = reading(0.01, 88.0, 60.0, 0.9, 0.9)
    # the spec's rule: ReBRAC's mean final score at least the data's level (57.1), over 3 or more finished seeds
    assert sort_variants(study(v, v, base_final=(50.0, 5))) is None
    assert "ReBRAC did not learn here (mean final score 50.0 against the data's 57.1), so nothing is judged." in \
        dataset_advice(study(v, v, base_final=(50.0, 5)))
    assert sort_variants(study(v, v, base_final=(57.1, 3))) is not None
    for unjudged in (None, (90.0, 2)):
        assert "not judged yet (fewer than 3 finished ReBRAC seeds" in dataset_advice(study(v, v, base_final=unjudged))
    assert "In short**: no radius helped" in advice([study(v, v, base_final=None)], "x")[-2]
    # a variant without a verdict yet (fewer than 3 seeds) is named, not counted as not helping
    pending = dataclasses.replace(reading(0.03, 85.0, 40.0, 0.5, 0.5), p_drop=None, drop_verdict=None)
    assert dataset_advice(study(v, pending)).endswith("Not judged yet (fewer than 3 seeds): RAORL (eps=0.03 std).")
    assert "not judged yet (fewer than 3 seeds of every RAORL radius)" in dataset_advice(study(pending, pending))


def test_the_readme_block_holds_the_advice_and_a_results_dir_without_a_study_is_refused(tmp_path: Path) -> None:
    root = tmp_path / "study"
    variant(root, "base", None, [90.0, 92.0, 94.0], [50.0, 52.0, 54.0], adversary=False)
    variant(root, "paper", None, [91.0, 92.0, 93.0], [51.0, 52.0, 53.0])
    variant(root, "wide", 0.1, [89.0, 90.0, 91.0], [80.0, 81.0, 82.0])   # drops 9 against 40, scores more: helps
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n<!-- raorl report radius: start -->\nSTALE\n<!-- raorl report radius: end -->\nkept\n")
    make_report(root, readme=readme, block="radius", part="radius-advice")
    text = readme.read_text()
    assert "STALE" not in text and text.endswith("<!-- raorl report radius: end -->\nkept\n")
    assert f"Generated by `raorl report {root} --readme {readme} --block radius --part radius-advice` from 3 runs." \
           in text
    assert "[study/report/report.md](study/report/report.md)" in text
    assert "train with RAORL (eps=0.1 std)" in text and "**In short**: RAORL (eps=0.1 std) helped on " in text
    plain = tmp_path / "plain"
    variant(plain, "base", None, [90.0, 92.0, 94.0], [50.0, 52.0, 54.0], adversary=False)
    with pytest.raises(ValueError, match=r"plain: no radius study to advise from .*leave out --part radius-advice"):
        make_report(plain, readme=readme, block="radius", part="radius-advice")
