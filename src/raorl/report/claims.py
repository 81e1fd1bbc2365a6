"""The paper's qualitative claims, judged on these results with rliable's statistics (:mod:`raorl.stats`).

A claim "A >= B" is judged on P(A > B), the probability that a run of A beats a run of B on a random
dataset, and its 95% stratified bootstrap interval over datasets x seeds: **held** when the interval
is above 0.5, **did not hold** when it is below, **inconclusive** when it contains 0.5. Final
scores are each seed's final evaluation where its trial has one (DONE's, :meth:`raorl.report.runs.Run.scored`),
else its last evaluation; where some are final evaluations, each dataset is also read on its own
(:mod:`raorl.report.per_dataset`), as the study that runs them asks. For the attacks, each seed's drop from the
smallest radius to its mean over the larger ones ("degrades less" = a smaller drop).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from raorl import stats
from raorl.markdown import count, table
from raorl.report.learned import MIN_SEEDS, Learned, below_data
from raorl.report.per_dataset import dataset_verdicts
from raorl.report.runs import Method, Run
from raorl.report.scores import Score, dataset_order
from raorl.report.tables import ATTACK_NAMES, SeedKey, robustness_curves

COMPARED = (("RAORL", "ReBRAC"), ("IQL+RA", "IQL"), ("TD3+BC+RA", "TD3+BC"))
"""(with the adversary, base algorithm): the paper claims the first two; the third tests the same plug-in."""


@dataclass(frozen=True)
class Comparison:
    """Method ``a`` against ``b`` over the datasets where both have results."""

    a: Method
    b: Method
    datasets: tuple[str, ...]
    x: np.ndarray
    """(runs, datasets) scores of ``a``."""
    y: np.ndarray
    """(runs, datasets) scores of ``b``."""
    note: str
    """How the runs were chosen, when cells have different numbers of seeds; empty otherwise."""
    cells: Mapping[str, tuple[Mapping[Any, float], Mapping[Any, float]]] = field(default_factory=dict)
    """dataset -> (a's per-seed values, b's) as given to :func:`compare`, every seed of every dataset (``x`` and
    ``y`` hold the ones rliable's equal run counts let in): what a dataset's own verdict reads."""

    @functools.cached_property
    def aggregates(self) -> dict[str, dict[str, stats.Estimate]]:
        return stats.aggregate({"a": self.x, "b": self.y})

    @functools.cached_property
    def improvement(self) -> stats.Estimate:
        return stats.probability_of_improvement(self.x, self.y)

    def without(self, datasets: Iterable[str]) -> Comparison | None:
        """The same comparison over the other datasets; None if none is left."""
        drop = set(datasets)
        keep = [i for i, d in enumerate(self.datasets) if d not in drop]
        if not keep:
            return None
        return Comparison(self.a, self.b, tuple(self.datasets[i] for i in keep), self.x[:, keep], self.y[:, keep],
                          self.note, {d: v for d, v in self.cells.items() if d not in drop})


def _matrix(cells: Sequence[Mapping[Any, float]], n: int) -> tuple[np.ndarray, str]:
    """(runs, tasks) from each task's per-seed values, the first ``n`` seeds of each: the same number of runs per
    task, as rliable needs."""
    columns = [[c[k] for k in sorted(c)[:n]] for c in cells]
    note = "" if all(len(c) == n for c in cells) else f"the first {n} seeds where a dataset has more"
    return np.array(columns, dtype=np.float64).T, note


def _seeds_used(have: Mapping[str, int]) -> int | None:
    """The number of seeds per dataset that puts the most (dataset, seed) pairs into a comparison, at least
    :data:`MIN_SEEDS` (ties: the smaller number, which keeps more datasets); None when no dataset has that many."""
    candidates = [n for n in set(have.values()) if n >= MIN_SEEDS]
    if not candidates:
        return None
    return max(candidates, key=lambda n: (n * sum(k >= n for k in have.values()), -n))


def compare(cells: Mapping[str, tuple[Mapping[Any, float], Mapping[Any, float]]], a: Method, b: Method) -> Comparison | None:
    """dataset -> (a's per-seed values, b's) as a comparison; None without a dataset where both have
    :data:`MIN_SEEDS` seeds (fewer give a bootstrap interval with no spread, and a verdict from nothing).

    rliable needs as many runs of a method on every task: the comparison takes ``n`` seeds of every dataset
    where both cells have at least ``n`` (the first ``n``, in seed order), with ``n`` chosen to compare the most
    (dataset, seed) pairs, so that neither a dataset whose trials are still coming in nor one with a seed more
    than the others cuts the rest down; the note names the datasets left out. With every cell complete,
    every dataset is in with all its seeds."""
    have = {d: min(len(va), len(vb)) for d, (va, vb) in cells.items() if va and vb}
    n = _seeds_used(have)
    if n is None:
        return None
    datasets = tuple(sorted((d for d, k in have.items() if k >= n), key=dataset_order))
    x, note_a = _matrix([cells[d][0] for d in datasets], n)
    y, note_b = _matrix([cells[d][1] for d in datasets], n)
    if note_a and note_a == note_b:
        notes = [f"both methods: {note_a}"]
    else:
        notes = [f"{m.label()}: {note}" for m, note in ((a, note_a), (b, note_b)) if note]
    left_out = sorted((d for d, k in have.items() if k < n), key=dataset_order)
    if left_out:
        names = ", ".join(f"{d} ({count(have[d], 'seed')})" for d in left_out)
        notes.append(f"left out with fewer seeds so far: {names}")
    return Comparison(a, b, datasets, x, y, "; ".join(notes), dict(cells))


def _paper_setting(methods: Iterable[Method], base_label: str) -> Method | None:
    """The method named ``base_label`` at the per-dataset default eps and alpha and no further overrides (the
    setting the paper's claims are about; runs with other settings have tables of their own), if any."""
    return next((m for m in methods if m.base_label == base_label and m.eps is None and m.alpha is None
                 and not m.overrides), None)


def score_comparisons(scores: dict[tuple[str, Method], Score]) -> list[Comparison]:
    """Every (method with the adversary, its base) of :data:`COMPARED` on final scores."""
    methods = {m for _, m in scores}
    out = []
    for label, _ in COMPARED:
        if (a := _paper_setting(methods, label)) is None:
            continue
        cells = {d: (scores[(d, a)].per_seed, scores[(d, a.base)].per_seed)
                 for d, m in scores if m == a and (d, a.base) in scores}
        comparison = compare(cells, a, a.base)
        if comparison is not None:
            out.append(comparison)
    return out


def _size(c: Comparison) -> str:
    return (f"{count(len(c.datasets), 'dataset')} x {c.x.shape[0]} vs {c.y.shape[0]} seeds"
            + (f"; {c.note}" if c.note else ""))


def _reading(c: Comparison) -> str:
    p, agg = c.improvement, c.aggregates
    return (f"**{stats.verdict(p)}**: P({c.a.base_label} > {c.b.base_label}) = {p.text(2)}; mean "
            f"{agg['a']['mean'].text()} vs {agg['b']['mean'].text()}, IQM {agg['a']['iqm'].text()} vs "
            f"{agg['b']['iqm'].text()} ({_size(c)})")


def claims(comparisons: Sequence[Comparison], pairs: Sequence[tuple[Run, Any]],
           results: Sequence[Learned] = (), reading: str | None = None) -> list[str]:
    """The paper's claims, each held / did not hold / inconclusive / not tested, computed from the results.

    ``results`` (raorl.report.learned) adds a second reading of a final-score claim without the datasets
    where the base algorithm ended below its data. ``reading`` (:func:`raorl.report.scores.final_reading`), given
    where some seed's final score is a final evaluation, is stated, and each dataset is read on its own too, as it
    is wherever a pooled comparison leaves seeds out (the first ``n`` of a dataset with more, or a dataset with
    fewer): a dataset's extra seeds are then judged somewhere."""
    leaves_out = any(c.note for c in comparisons)
    per_dataset = reading is not None or leaves_out
    alone = f"also judged alone, on every finished seed of both there (no verdict under {MIN_SEEDS} seeds of each)."
    if reading is not None:
        how = f"; {reading}. Each dataset is {alone}"
    elif leaves_out:
        how = f". Where a pooled claim leaves seeds out, each dataset is {alone}"
    else:
        how = "."
    lines = ["## Claims", "",
             "Judged on P(A > B) with its 95% stratified bootstrap interval over datasets x seeds (rliable): held "
             "above 0.5, did not hold below, inconclusive when the interval contains 0.5" + how, ""]
    by_label = {c.a.base_label: c for c in comparisons}
    for label, base_label in COMPARED:
        what = f"{label} >= {base_label} (final score)"
        c = by_label.get(label)
        if c is None:
            if label != "TD3+BC+RA":  # the paper's claims are always listed; the third only when tested
                lines.append(f"- {what}: not tested (no dataset has {MIN_SEEDS} finished seeds of both).")
            continue
        lines.append(f"- {what}: {_reading(c)}.")
        if per_dataset:
            lines += [f"  - {v.text(c.a.base_label, c.b.base_label)}." for v in dataset_verdicts(c.cells)]
        below = [d for d in below_data(results, c.b) if d in c.datasets]
        if below:
            rest = c.without(below)
            where = f"without the datasets where {base_label} ended below its data ({', '.join(below)})"
            lines.append(f"  - {where}: " + ("not testable (no dataset left)." if rest is None else
                                             f"{_reading(rest)}."))
    lines += _attack_claims(pairs)
    return [*lines, ""]


def _attack_claims(pairs: Sequence[tuple[Run, Any]]) -> list[str]:
    curves = robustness_curves(pairs)
    attacks = sorted({lab for (_, lab) in curves if lab.split()[0] in ATTACK_NAMES})
    if not attacks:
        return ["- RAORL degrades less than ReBRAC under attack: not tested (no attack results)."]
    lines = []
    for label in attacks:
        what = f"RAORL degrades less than ReBRAC under the {label} attack"
        cells: dict[str, tuple[dict[SeedKey, float], dict[SeedKey, float]]] = {}
        other_radii = []
        a = _paper_setting({m for (_, lab), per in curves.items() if lab == label for m in per}, "RAORL")
        for (dataset, lab), per in curves.items():
            if a is None or lab != label or a not in per or a.base not in per:
                continue
            if sorted(per[a].points) != sorted(per[a.base].points):
                other_radii.append(dataset)  # drops over different radii are not the same quantity
                continue
            # a smaller drop is the better outcome: compare the negated drops
            cells[dataset] = ({k: -v for k, v in per[a].drops().items()},
                              {k: -v for k, v in per[a.base].drops().items()})
        c = None if a is None else compare(cells, a, a.base)
        unmatched = (f" Left out, the two methods swept at different radii: {', '.join(sorted(other_radii, key=dataset_order))}."
                     if other_radii else "")
        if c is None:
            lines.append(f"- {what}: not tested (no dataset has both curves over the same radii with "
                         f"{MIN_SEEDS} seeds each).{unmatched}")
            continue
        da, db = float(-c.x.mean()), float(-c.y.mean())
        numbers = (f"mean drop from the smallest radius to the mean over the larger ones {da:.1f} (RAORL) vs "
                   f"{db:.1f} (ReBRAC), {_size(c)}")
        if da < 0 and db < 0:
            # the attack raised both scores: neither degraded, so "less" has no meaning here
            lines.append(f"- {what}: **not testable**: the attack raised both methods' scores ({numbers}).{unmatched}")
            continue
        p = c.improvement
        lines.append(f"- {what}: **{stats.verdict(p)}**: P(RAORL's drop < ReBRAC's) = {p.text(2)}; {numbers}.{unmatched}")
    return lines


RECENT = 3
"""Evaluations averaged in the statistics' second reading (the tuning's selection rule, docs/tuning.md)."""


def _statistics_rows(c: Comparison) -> list[list[str]]:
    agg, p = c.aggregates, c.improvement
    rows = [["aggregate mean", agg["a"]["mean"].text(), agg["b"]["mean"].text()],
            ["aggregate IQM", agg["a"]["iqm"].text(), agg["b"]["iqm"].text()],
            [f"P({c.a.label()} > {c.b.label()})", p.text(2), ""]]
    per_a, per_b = stats.per_task(c.x), stats.per_task(c.y)
    for d, (ma, sa, ea), (mb, sb, eb) in zip(c.datasets, per_a, per_b):
        rows.append([d, f"{ma:.1f} ± {sa:.1f} [{ea.low:.1f}, {ea.high:.1f}]",
                     f"{mb:.1f} ± {sb:.1f} [{eb.low:.1f}, {eb.high:.1f}]"])
    return rows


def statistics(comparisons: Sequence[Comparison], recent: Sequence[Comparison] = (),
               reading: str | None = None) -> list[str]:
    """Per comparison: aggregate mean and IQM with intervals, P(improvement), and each dataset's mean, std and
    interval; then the same on ``recent`` (the comparisons on each seed's mean of its last :data:`RECENT` training
    evaluations), where one matches. ``reading`` (:func:`raorl.report.scores.final_reading`) says what the final
    score is, where some seed's is a final evaluation."""
    by_pair = {(c.a, c.b): c for c in recent}
    out = []
    for c in comparisons:
        la, lb = c.a.label(), c.b.label()
        out += [f"## Statistics: {la} vs {lb}", "",
                f"Final normalised score over {_size(c)}" + ("" if reading is None else f"; {reading}") + ". "
                "Aggregates over datasets x seeds and per-dataset means with 95% stratified bootstrap intervals "
                "[low, high] (rliable); per dataset mean ± std over seeds.", "",
                *table(["", la, lb], _statistics_rows(c)), ""]
        if (r := by_pair.get((c.a, c.b))) is not None:
            out += [(f"The same on each seed's mean of its last {RECENT} evaluations, over {_size(r)}: a less noisy "
                     "reading of where a seed ended, shown to judge the final score's evaluation noise; the claims "
                     "keep the final score, the rule fixed before the runs." if reading is None else
                     f"Beside it, the same on each seed's mean of its last {RECENT} training evaluations (not its "
                     f"final evaluation), over {_size(r)}: where the training curve ended, to set the final "
                     "evaluation against; the claims keep the final score, the rule fixed before the runs."), "",
                    *table(["", la, lb], _statistics_rows(r)), ""]
    return out
