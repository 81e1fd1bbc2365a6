"""A pilot's budget rule, read from its runs (``raorl report DIR --budgets 200000 300000 400000``).

The rule of ``configs/sweeps/antmaze_pilot.yaml``: a (dataset, method)'s budget B is the smallest candidate at
which EVERY seed's mean of its :data:`WINDOW` evaluations up to B (at B and the two before it) is above the data's
level (config.json's data.level: D4RL-normalised return, or AntMaze's success rate x 100). Until every seed has
been evaluated at a candidate, that candidate is pending, and so is everything after it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from raorl.markdown import updates
from raorl.report.learned import DataLevel
from raorl.report.runs import Method, Run

WINDOW = 3
"""Evaluations a seed's mean up to B is taken over: B's and the two before it."""


@dataclass(frozen=True)
class Reading:
    """One (dataset, method)'s readings at each candidate budget."""

    dataset: str
    method: Method
    level: float
    means: dict[int, dict[int, float | None]]
    """seed -> candidate -> the mean of its WINDOW evaluations up to it (None: not evaluated that far yet)."""
    budget: int | None
    """The smallest candidate the rule fixes, or None."""
    state: Literal["fixed", "pending", "not reached"]
    """fixed: B found; pending: some seed not yet evaluated at the next candidate; not reached: no candidate."""


def window_mean(rows: Sequence[Mapping], budget: int) -> float | None:
    """Mean score of the WINDOW evaluations at or before ``budget`` of one seed's rows (step order); None if the
    seed has no evaluation at ``budget`` or fewer than WINDOW up to it."""
    upto = [r for r in rows if int(r["step"]) <= budget]
    if not upto or int(upto[-1]["step"]) != budget or len(upto) < WINDOW:
        return None
    return float(np.mean([float(r["score_mean"]) for r in upto[-WINDOW:]]))


def read_budgets(runs: Iterable[Run], levels: Mapping[str, DataLevel], budgets: Sequence[int],
                 seeds: int | None = None) -> list[Reading]:
    """The rule applied to every (dataset, method) of ``runs`` with a data level (module docstring); with ``seeds``
    (a sweep's seeds per configuration) a cell with fewer seeds started is pending whatever its seeds read."""
    if not budgets:
        return []
    cells: dict[tuple[str, Method], dict[int, list[Mapping]]] = {}
    for run in runs:
        for seed, rows in run.by_seed.items():
            cells.setdefault((run.dataset, run.method), {})[seed] = rows
    out = []
    for (dataset, method), by_seed in cells.items():
        if dataset not in levels:
            continue
        level = levels[dataset].level
        means = {s: {b: window_mean(rows, b) for b in budgets} for s, rows in sorted(by_seed.items())}
        budget, state = None, "not reached"
        for b in sorted(budgets):
            if seeds is not None and len(means) < seeds:
                state = "pending"
                break
            values = [m[b] for m in means.values()]
            if any(v is None for v in values):
                state = "pending"
                break
            if all(v > level for v in values):
                budget, state = b, "fixed"
                break
        out.append(Reading(dataset, method, level, means, budget, state))
    return out


def budget_section(readings: Sequence[Reading], budgets: Sequence[int]) -> list[str]:
    """The report's "Budget pilot" section: each seed's means up to each candidate, and the B the rule fixes."""
    if not readings or not budgets:
        return []
    heads = " | ".join(f"up to {updates(b)}" for b in budgets)
    lines = ["## Budget pilot", "",
             f"Each seed's mean score over its {WINDOW} evaluations up to B (B's and the two before it; success x 100 "
             "on AntMaze) against the data's level. B is the smallest candidate at which every seed is above it "
             "(raorl.report.pilot); a candidate no seed has reached yet is pending.", "",
             f"| dataset | method | data's level | seed | {heads} |", "|---|---|---:|---:|" + "---:|" * len(budgets)]
    for r in readings:
        for seed, means in r.means.items():
            cells = " | ".join("–" if means[b] is None else f"{means[b]:.1f}" for b in budgets)
            lines.append(f"| {r.dataset} | {r.method.label()} | {r.level:.1f} | {seed} | {cells} |")
    lines.append("")
    for r in readings:
        if r.state == "fixed":
            verdict = f"**B = {r.budget:,}**"
        elif r.state == "pending":
            ruled_out = [b for b in budgets if all(m[b] is not None for m in r.means.values())]
            verdict = ("pending: " + (f"not {', '.join(map(updates, ruled_out))} (a seed at or below "
                                      "the data there); " if ruled_out else "")
                       + "not every seed has been evaluated at the next candidate")
        else:
            verdict = f"not reached by {max(budgets):,}: no candidate has every seed above the data"
        lines.append(f"- {r.dataset}, {r.method.label()}: {verdict}")
    return [*lines, ""]
