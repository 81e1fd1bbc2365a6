"""Scores judged on a sweep trial's final evaluation (DONE's ``final``), the mean of the last 3 training evaluations
beside it, and the claim read on each dataset alone: hand-written trial directories with hand-computed values."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from raorl.report import find_runs, make_report
from raorl.report.per_dataset import DatasetVerdict, dataset_verdicts
from raorl.report.runs import Method
from raorl.report.scores import Score, final_reading, final_scores
from raorl.sweep.status import write_done
from tests.report.test_report import header_of, row_of, write_run

PLAY, LARGE = "raorl/antmaze/medium-play-v0", "raorl/antmaze/large-play-v0"
DIVERSE, LARGE_DIVERSE = "raorl/antmaze/medium-diverse-v0", "raorl/antmaze/large-diverse-v0"
REBRAC, RAORL = Method("rebrac", False), Method("rebrac", True)
EVERY = 25
"""Updates between two training evaluations of :func:`trial`."""


def trial(root: Path, name: str, dataset: str, adversary: bool, evaluations: list[list[float]],
          final: list[float] | None, episodes: int = 100, level: float = 6.2) -> Path:
    """A finished sweep trial as raorl.sweep.trial leaves it: config.json, metrics.jsonl with an evaluation every
    :data:`EVERY` updates (``evaluations[i]``: each seed's score at the i-th, seeds from 0) and a DONE marker, which
    holds each seed's final evaluation on ``episodes`` episodes where ``final`` is given."""
    steps = EVERY * len(evaluations)
    run = write_run(root, name, dataset, "rebrac", adversary, evaluations[-1], steps=steps, data_level=level)
    rows = [{"step": EVERY * (i + 1), "seed": seed, "score_mean": v, "score_std": 0.0}
            for i, at in enumerate(evaluations) for seed, v in enumerate(at)]
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    marker = {"name": name, "step": steps, "seeds": list(range(len(evaluations[-1]))), "scores": evaluations[-1],
              "train": {}, "robustness": []}
    if final is not None:
        marker["final"] = {"episodes": episodes, "seed": 2_000_000_000, "step": steps, "scores": final,
                           "score_mean": sum(final) / len(final), "wall_s": 40.0}
    write_done(run, marker)
    return run


# three seeds: last evaluations 60, 30, 0; means of the last three evaluations (10+20+60)/3 = 30, (0+30+30)/3 = 20,
# (30+30+0)/3 = 20; final evaluations 40, 35, 12
CURVE = [[0.0, 0.0, 0.0], [10.0, 0.0, 30.0], [20.0, 30.0, 30.0], [60.0, 30.0, 0.0]]
FINALS = [40.0, 35.0, 12.0]


def test_a_run_with_a_final_evaluation_is_scored_by_it_not_by_its_last_evaluation(tmp_path: Path) -> None:
    trial(tmp_path, "play_base", PLAY, False, CURVE, FINALS)
    trial(tmp_path, "large_base", LARGE, False, CURVE, None)  # its spec had no final evaluation
    runs = find_runs(tmp_path)
    scores = final_scores(runs)
    assert scores[(PLAY, REBRAC)].per_seed == {0: 40.0, 1: 35.0, 2: 12.0}
    assert scores[(PLAY, REBRAC)].final_episodes == {0: 100, 1: 100, 2: 100}
    assert scores[(LARGE, REBRAC)].per_seed == {0: 60.0, 1: 30.0, 2: 0.0}
    assert scores[(LARGE, REBRAC)].final_episodes == {}
    # the reading beside it: the mean of the last three training evaluations, whatever DONE holds
    recent = final_scores(runs, last=3)
    assert recent[(PLAY, REBRAC)].per_seed == {0: 30.0, 1: 20.0, 2: 20.0}
    assert recent[(PLAY, REBRAC)].final_episodes == {}
    assert final_scores(runs, finished_only=True)[(PLAY, REBRAC)].per_seed == {0: 40.0, 1: 35.0, 2: 12.0}
    (play,) = [r for r in runs if r.dataset == PLAY]
    assert play.done is not None and play.done.final is not None
    assert play.done.final.scores == {0: 40.0, 1: 35.0, 2: 12.0}
    assert play.scored() == {0: (100, 40.0, 100), 1: (100, 35.0, 100), 2: (100, 12.0, 100)}


def score(values: dict[int, float], episodes: dict[int, int]) -> Score:
    return Score(values, True, frozenset({(100, 256)}), episodes)


def test_the_reading_names_the_episodes_and_the_seeds_without_a_final_evaluation() -> None:
    assert final_reading([score({0: 1.0, 1: 2.0}, {})]) is None  # the texts every earlier report has
    assert final_reading([score({0: 1.0}, {0: 100}), score({3: 2.0}, {3: 100})]) == (
        "a seed's final score is its last checkpoint's score on 100 episodes (DONE's final evaluation)")
    assert final_reading([score({0: 1.0, 1: 2.0, 2: 3.0}, {0: 100}), score({0: 5.0}, {0: 50})]) == (
        "a seed's final score is its last checkpoint's score on 50 or 100 episodes (DONE's final evaluation); "
        "for the 2 seeds without one yet, their last training evaluation")


def test_a_final_evaluation_that_does_not_match_the_seeds_names_the_file(tmp_path: Path) -> None:
    run = trial(tmp_path, "play_base", PLAY, False, CURVE, FINALS)
    marker = json.loads((run / "DONE").read_text())
    marker["final"]["scores"] = [40.0]
    write_done(run, marker)
    with pytest.raises(ValueError, match=r"play_base/DONE: field final.scores: 1 scores for the trial's seeds "
                                         r"\[0, 1, 2\]"):
        find_runs(tmp_path)
    marker["final"] = {"episodes": 100}
    write_done(run, marker)
    with pytest.raises(ValueError, match=r"play_base/DONE: field final.step: required"):
        find_runs(tmp_path)


@pytest.fixture
def study(tmp_path: Path) -> Path:
    """Four mazes, every trial with its final evaluation: RAORL above ReBRAC on medium-play in every pair of
    seeds, below it on large-play, tied on medium-diverse, and with two seeds only on large-diverse."""
    for dataset, slug, raorl, rebrac in ((PLAY, "mp", [60.0, 61.0, 62.0], [40.0, 35.0, 12.0]),
                                         (LARGE, "lp", [10.0, 10.0, 10.0], [30.0, 30.0, 30.0]),
                                         (DIVERSE, "md", [50.0, 50.0, 50.0], [50.0, 50.0, 50.0]),
                                         (LARGE_DIVERSE, "ld", [70.0, 70.0], [0.0, 0.0, 0.0])):
        trial(tmp_path, f"{slug}_raorl", dataset, True, [[0.0] * len(raorl), [20.0] * len(raorl)], raorl)
        trial(tmp_path, f"{slug}_base", dataset, False, CURVE if slug == "mp" else [[0.0] * 3, [20.0] * 3], rebrac)
    return tmp_path


def report_of(root: Path) -> str:
    make_report(root)
    return (root / "report" / "report.md").read_text()


def test_table1_statistics_and_learned_table_read_the_finals(study: Path) -> None:
    text = report_of(study)
    reading = "a seed's final score is its last checkpoint's score on 100 episodes (DONE's final evaluation)"
    # ReBRAC's finals 40, 35, 12: mean 29, population std sqrt((121 + 36 + 289) / 3) = 12.2; RAORL's 60-62
    assert header_of(text, "## Table 1") == ["Dataset", "Data", "RAORL", "RAORL (paper)", "ReBRAC", "ReBRAC (paper)"]
    row = row_of(text, PLAY, "## Table 1")
    assert row[:3] == [PLAY, "6.2", "61.0 [60.0, 62.0]"] and row[4] == "29.0 [12.0, 40.0]"
    assert ("Mean over seeds with its 95% stratified bootstrap interval (rliable) of each seed's final score; "
            f"{reading}.") in text
    assert f"Final normalised score, mean ± std over seeds; {reading}." in text  # the ablation
    stats = text[text.index("## Statistics: RAORL vs ReBRAC"):]
    assert (f"Final normalised score over 3 datasets x 3 vs 3 seeds; left out with fewer seeds so far: "
            f"{LARGE_DIVERSE} (2 seeds); {reading}.") in stats
    assert row_of(stats, PLAY, "## Statistics")[2].startswith("29.0 ± 12.2 [")
    # beside it, each seed's mean of its last three training evaluations: ReBRAC's 30, 20, 20 on medium-play
    beside = stats[stats.index("Beside it, the same on each seed's mean of its last 3 training evaluations"):]
    assert row_of(beside, PLAY, "Beside it")[2].startswith("23.3 ± 4.7 [")
    # the learned table: ReBRAC's finals on medium-play, not its last evaluations (mean 30)
    learned = text[text.index("## Did the base algorithms learn?"):text.index("## Table 1")]
    assert row_of(learned, PLAY, "## Did")[2].startswith("29.0 [") and f"seeds); {reading}." in learned


def test_the_claim_is_read_on_each_dataset_alone_as_well(study: Path) -> None:
    text = report_of(study)
    claims = text[text.index("## Claims"):text.index("## Did the base")]
    assert "Each dataset is also judged alone, on every finished seed of both there (no verdict under 3 seeds of " \
           "each)." in claims
    lines = claims.splitlines()
    at = next(i for i, ln in enumerate(lines) if ln.startswith("- RAORL >= ReBRAC (final score): "))
    # pooled over the three mazes with 3 seeds of both: P = (1 + 0 + 0.5) / 3
    assert "P(RAORL > ReBRAC) = 0.50 [" in lines[at]
    assert lines[at + 1:at + 5] == [
        f"  - on {PLAY} alone: **held**: P(RAORL > ReBRAC) = 1.00 [1.00, 1.00]; mean 61.0 vs 29.0 (3 vs 3 seeds).",
        f"  - on {LARGE} alone: **did not hold**: P(RAORL > ReBRAC) = 0.00 [0.00, 0.00]; mean 10.0 vs 30.0 "
        "(3 vs 3 seeds).",
        f"  - on {DIVERSE} alone: **inconclusive**: P(RAORL > ReBRAC) = 0.50 [0.50, 0.50]; mean 50.0 vs 50.0 "
        "(3 vs 3 seeds).",
        f"  - on {LARGE_DIVERSE} alone: no verdict (2 vs 3 seeds; 3 of each needed).",
    ]


def test_without_final_evaluations_the_report_reads_as_before(tmp_path: Path) -> None:
    for dataset, slug in ((PLAY, "mp"), (LARGE, "lp")):
        trial(tmp_path, f"{slug}_raorl", dataset, True, [[0.0] * 3, [60.0, 61.0, 62.0]], None)
        trial(tmp_path, f"{slug}_base", dataset, False, CURVE, None)
    text = report_of(tmp_path)
    # every seed is in the pooled claim, so no dataset is judged alone
    assert "DONE's final evaluation" not in text and " alone: " not in text
    assert "Where a pooled claim leaves seeds out" not in text
    assert "Mean ± std over seeds of each seed's last evaluation." in text
    assert row_of(text, PLAY, "## Table 1")[4] == "30.0 ± 24.5"  # the last evaluations 60, 30, 0


def test_dataset_verdicts_by_hand() -> None:
    # pairs of (3, 4, 5) against (1, 2, 3): every one a win but 3 against 3, a tie: (8 + 0.5) / 9
    (v,) = dataset_verdicts({PLAY: ({0: 3.0, 1: 4.0, 2: 5.0}, {0: 1.0, 1: 2.0, 2: 3.0})})
    assert v.improvement is not None and round(v.improvement.value, 4) == round(8.5 / 9, 4)
    line = v.text("RAORL", "ReBRAC")
    assert line.startswith(f"on {PLAY} alone: **") and "P(RAORL > ReBRAC) = 0.94 [" in line
    # fewer than three seeds of either method: no verdict, whatever the difference
    few = DatasetVerdict(PLAY, (90.0, 91.0), (0.0, 0.0, 0.0))
    assert few.improvement is None and few.verdict == "no verdict"
    assert DatasetVerdict(PLAY, (90.0, 91.0, 92.0), (0.0,)).verdict == "no verdict"
    # datasets in the paper's order; one where a method has no seed yet is not a verdict at all
    verdicts = dataset_verdicts({LARGE: ({0: 1.0}, {0: 1.0}), PLAY: ({0: 1.0}, {0: 1.0}), DIVERSE: ({}, {0: 1.0})})
    assert [v.dataset for v in verdicts] == [PLAY, LARGE]


def test_without_final_evaluations_a_dataset_with_more_seeds_is_judged_alone(tmp_path: Path) -> None:
    """The pooled claim takes the first 3 seeds where medium-play has 5 (rliable needs as many runs per task): the
    two extra seeds must still be judged, on that dataset alone."""
    trial(tmp_path, "mp_raorl", PLAY, True, [[0.0] * 5, [60.0, 61.0, 62.0, 10.0, 10.0]], None)
    trial(tmp_path, "mp_base", PLAY, False, [[0.0] * 5, [40.0, 35.0, 12.0, 50.0, 50.0]], None)
    trial(tmp_path, "lp_raorl", LARGE, True, [[0.0] * 3, [30.0] * 3], None)
    trial(tmp_path, "lp_base", LARGE, False, [[0.0] * 3, [30.0] * 3], None)
    text = report_of(tmp_path)
    claims = text[text.index("## Claims"):text.index("## Did the base")]
    assert "Where a pooled claim leaves seeds out, each dataset is also judged alone, on every finished seed" in claims
    lines = claims.splitlines()
    at = next(i for i, ln in enumerate(lines) if ln.startswith("- RAORL >= ReBRAC (final score): "))
    assert "(2 datasets x 3 vs 3 seeds; both methods: the first 3 seeds where a dataset has more)" in lines[at]
    # medium-play on its 5 x 5 pairs: RAORL's 60-62 beat all five of ReBRAC's, its two 10s none: 15 / 25
    assert lines[at + 1].startswith(f"  - on {PLAY} alone: **inconclusive**: P(RAORL > ReBRAC) = 0.60 [")
    assert lines[at + 1].endswith("; mean 40.6 vs 37.4 (5 vs 5 seeds).")
    assert lines[at + 2].startswith(f"  - on {LARGE} alone: **inconclusive**: P(RAORL > ReBRAC) = 0.50 [0.50, 0.50]")
