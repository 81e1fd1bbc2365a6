"""Did the base algorithms learn? Each base algorithm's final score set against its training data's own level.

A comparison "with the adversary vs without" says something about the adversary only where the base
algorithm has learned a policy at least as good as the data it was given (the behaviour level: the
D4RL-normalised mean episode return, AntMaze's success rate x 100; raorl.data.TransitionDataset.data_level).
Where the base ends below its data, both methods are policies that have not learned and their
difference is not the paper's question. Judged like the claims (:mod:`raorl.report.claims`), on the
95% stratified bootstrap interval of the mean final score over seeds (rliable's, :func:`raorl.stats.per_task`):

* **above the data**: the whole interval is above the data's level;
* **below the data**: the whole interval is below it;
* **at the data's level**: the interval contains it;

and no standing with fewer than :data:`MIN_SEEDS` seeds.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Literal

from raorl import stats
from raorl.markdown import DASH, count, table
from raorl.report.runs import Method, Run, column_labels
from raorl.report.scores import Score, dataset_order, method_order

Standing = Literal["above the data", "at the data's level", "below the data"]
MIN_SEEDS = 3
"""Fewest finished seeds that get a standing (the bootstrap interval of two seeds is just their range)."""
AGREE = 0.1
"""Largest difference (normalised points) between runs' records of one dataset's level that counts as one level."""


@dataclass(frozen=True)
class DataLevel:
    """One dataset's own level as its runs recorded it."""

    level: float
    """The highest recorded level (the stricter bar where runs disagree)."""
    lowest: float
    """The lowest recorded level (``level`` where the runs agree)."""
    builds: int = 1
    """How many different builds of the dataset its runs trained on (distinct data records in their config.json):
    a build is deterministic on one machine, but its rollouts differ between CPUs (docs/datasets.md)."""

    def text(self) -> str:
        if self.builds == 1:
            return f"{self.level:.1f}"
        spread = f": levels {self.lowest:.1f}-{self.level:.1f}" if self.level - self.lowest > AGREE else ""
        return f"{self.level:.1f} ({self.builds} builds{spread})"


def data_levels(runs: Iterable[Run]) -> dict[str, DataLevel]:
    """dataset -> its level, from the runs that recorded one (config.json's data.level)."""
    seen: dict[str, list[float]] = {}
    builds: dict[str, set[tuple]] = {}
    for run in runs:
        if run.data_level is not None:
            seen.setdefault(run.dataset, []).append(run.data_level)
            builds.setdefault(run.dataset, set()).add((run.data_build, run.data_level))
    return {d: DataLevel(max(v), min(v), len(builds[d])) for d, v in seen.items()}


def standing(score: stats.Estimate, level: float, seeds: int) -> Standing | None:
    """Where a mean score's 95% interval lies against the data's ``level`` (the module's rule); None with fewer
    than :data:`MIN_SEEDS` seeds."""
    if seeds < MIN_SEEDS:
        return None
    if score.low > level:
        return "above the data"
    if score.high < level:
        return "below the data"
    return "at the data's level"


@dataclass(frozen=True)
class Learned:
    """A base algorithm's mean final score on one dataset, with its interval, against the data's level."""

    dataset: str
    method: Method
    level: float
    score: stats.Estimate
    seeds: int

    @property
    def standing(self) -> Standing | None:
        return standing(self.score, self.level, self.seeds)


def learned(scores: Mapping[tuple[str, Method], Score], levels: Mapping[str, DataLevel]) -> list[Learned]:
    """Every base algorithm (no adversary) on every dataset with a recorded level; ``scores`` of finished seeds."""
    out = []
    for (dataset, method), score in scores.items():
        if method.adversary or dataset not in levels:
            continue
        estimate = stats.mean_interval(score.per_seed[k] for k in sorted(score.per_seed))
        out.append(Learned(dataset, method, levels[dataset].level, estimate, len(score.per_seed)))
    return sorted(out, key=lambda x: (dataset_order(x.dataset), method_order(x.method)))


def below_data(results: Iterable[Learned], method: Method) -> tuple[str, ...]:
    """The datasets on which ``method`` ended below its data."""
    return tuple(x.dataset for x in results if x.method == method and x.standing == "below the data")


def section(results: list[Learned], levels: Mapping[str, DataLevel], reading: str | None = None) -> list[str]:
    """Markdown: datasets x base algorithms, each cell the mean final score, its interval and its standing;
    ``reading`` (:func:`raorl.report.scores.final_reading`) says what the final score is, where some seed's is a
    final evaluation."""
    if not results:
        return []
    methods = sorted({x.method for x in results}, key=method_order)
    labels = column_labels(methods)
    by_key = {(x.dataset, x.method): x for x in results}
    rows = []
    for d in sorted({x.dataset for x in results}, key=dataset_order):
        level = levels[d]
        row = [d, level.text()]
        for m in methods:
            x = by_key.get((d, m))
            row.append(DASH if x is None else f"{x.score.value:.1f} ({count(x.seeds, 'seed')})" if x.standing is None
                       else f"{x.score.text()} {x.standing}")
        rows.append(row)
    below = [x for x in results if x.standing == "below the data"]

    def methods_on(standing: Standing | None) -> str:
        """'ReBRAC, IQL on d1; ReBRAC on d2' for the results of ``standing``, empty if none."""
        by_dataset: dict[str, list[str]] = {}
        for x in results:
            if x.standing == standing:
                by_dataset.setdefault(x.dataset, []).append(labels[x.method])
        return "; ".join(f"{', '.join(ms)} on {d}" for d, ms in by_dataset.items())

    if all(x.standing is None for x in results):
        verdict = f"No base algorithm has {MIN_SEEDS} finished seeds on a dataset yet, so none is judged."
    elif not below:
        verdict = "Every base algorithm with enough seeds ended at or above its data's level."
    else:
        verdict = ("Below the data, so not learned at this budget: "
                   + "; ".join(f"{labels[x.method]} on {x.dataset} ({x.score.text()} vs {x.level:.1f})"
                               for x in below)
                   + ". Where such a base is compared with its adversary version, the claim is read a second time "
                   "without these datasets.")
    if at := methods_on("at the data's level"):
        verdict += f" Not shown to exceed the data (the interval contains its level): {at}."
    unjudged = methods_on(None)
    if unjudged and any(x.standing is not None for x in results):  # else the verdict says none is judged
        verdict += f" Not judged yet (fewer than {MIN_SEEDS} finished seeds): {unjudged}."
    return ["## Did the base algorithms learn?", "",
            "Each base algorithm's mean final normalised score with its 95% stratified bootstrap interval over "
            "seeds (rliable), against the data's own level (the normalised mean return of its episodes; AntMaze: "
            "success rate x 100): above / at / below the data when the interval lies above / contains / lies "
            f"below it (no standing under {MIN_SEEDS} seeds)" + ("" if reading is None else f"; {reading}")
            + ". A comparison with the adversary means something only "
            "where the base has learned.", "",
            *table(["Dataset", "Data", *(labels[m] for m in methods)], rows), "", verdict, ""]
