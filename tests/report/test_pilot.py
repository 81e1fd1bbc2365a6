"""The pilot's budget rule (raorl.report.pilot) on hand-made learning curves."""

from __future__ import annotations

from pathlib import Path

from raorl.report.learned import DataLevel
from raorl.report.pilot import budget_section, read_budgets, window_mean
from raorl.report.runs import Method, Run

BUDGETS = (200, 300, 400)


def run(seed: int, scores: list[float], every: int = 50) -> Run:
    rows = tuple({"step": every * (i + 1), "seed": seed, "score_mean": s} for i, s in enumerate(scores))
    return Run(Path(f"r{seed}"), "maze", Method("rebrac", False), 400, 256, rows, data_level=6.2)


def test_window_mean_is_the_three_evaluations_up_to_b() -> None:
    rows = run(0, [0, 0, 0, 6, 12, 30, 0, 0]).history
    assert window_mean(rows, 300) == 16.0 and window_mean(rows, 200) == 2.0
    assert window_mean(rows, 100) is None  # two evaluations only
    assert window_mean(rows[:5], 300) is None  # not evaluated at 300 yet


def test_b_is_the_smallest_budget_at_which_every_seed_is_above_the_data() -> None:
    levels = {"maze": DataLevel(6.2, 6.2)}
    # seed 0 is above the data from 200 on, seed 1 only from 300: B = 300
    runs = [run(0, [0, 10, 10, 10, 10, 10, 10, 10]), run(1, [0, 0, 0, 0, 20, 20, 0, 0])]
    (reading,) = read_budgets(runs, levels, BUDGETS, seeds=2)
    assert (reading.state, reading.budget) == ("fixed", 300)
    assert reading.means[1] == {200: 0.0, 300: 40 / 3, 400: 20 / 3}
    # equal to the data's level is not above it
    (flat,) = read_budgets([run(0, [6.2] * 8), run(1, [6.2] * 8)], levels, BUDGETS, seeds=2)
    assert (flat.state, flat.budget) == ("not reached", None)
    lines = "\n".join(budget_section([reading, flat], BUDGETS))
    assert "**B = 300**" in lines and "not reached by 400" in lines


def test_a_seed_not_started_or_not_far_enough_keeps_the_budget_pending() -> None:
    levels = {"maze": DataLevel(6.2, 6.2)}
    (one,) = read_budgets([run(0, [50] * 8)], levels, BUDGETS, seeds=2)
    assert one.state == "pending" and one.budget is None
    (short,) = read_budgets([run(0, [50] * 8), run(1, [0, 0, 0])], levels, BUDGETS, seeds=2)
    assert short.state == "pending"
    assert read_budgets([run(0, [50] * 8)], levels, ()) == [] and budget_section([one], ()) == []
    # medium-play's reading at 200k: one seed below the data, so 200k is ruled out and 300k is pending
    (later,) = read_budgets([run(0, [0, 2, 2, 2]), run(1, [0, 18, 4, 4])], levels, BUDGETS, seeds=2)
    assert later.state == "pending"
    assert "pending: not 200 (a seed at or below the data there)" in "\n".join(budget_section([later], BUDGETS))
