"""The report's figures: learning curves per dataset, and the robustness plots of raorl.robustness."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from raorl import stats
from raorl.curves import Band, by_step, plot_bands
from raorl.data.spec import parse as parse_spec
from raorl.markdown import count, updates
from raorl.report.learned import data_levels
from raorl.report.runs import Method, Run, column_labels
from raorl.report.scores import method_order

INTERVAL = "mean and 95% bootstrap interval over seeds"
"""What a report curve's line and band are (in every figure's title)."""


def interval_band(rows: Iterable[Mapping[str, Any]]) -> Band:
    """At each step, the mean over the seeds evaluated there and its 95% percentile bootstrap interval
    (:func:`raorl.stats.per_task`, the intervals of the report's tables; a point where one seed is in)."""
    steps = by_step(rows)
    estimates = [stats.mean_interval(v) for v in steps.values()]
    return Band(tuple(steps), tuple(e.value for e in estimates), tuple(e.low for e in estimates),
                tuple(e.high for e in estimates))


@dataclass(frozen=True)
class DatasetCurves:
    """What one dataset's learning-curve figure draws."""

    bands: dict[str, Band]
    """Legend label ("RAORL (5 seeds)") -> its method's curve, in the tables' method order."""
    level: float | None
    """The data's own level (the bar the *Did the base algorithms learn?* table judges by), where recorded."""


def seed_note(rows: Iterable[Mapping[str, Any]]) -> str:
    """How many seeds a curve pools ("5 seeds"), and from which step on its points rest on fewer ("5 seeds; fewer from
    50k"), as while some of its trials are still running: the legend should not claim seeds a point lacks."""
    rows = list(rows)
    seeds = len({int(row["seed"]) for row in rows})
    short = [step for step, values in by_step(rows).items() if len(values) < seeds]
    if not short:
        return count(seeds, "seed")
    return f"{count(seeds, 'seed')}; fewer from {updates(min(short))}"


def dataset_curves(runs: Sequence[Run]) -> dict[str, DatasetCurves]:
    """dataset -> its figure's curves: per method, the rows of all its runs pooled, as :func:`interval_band`."""
    levels = data_levels(runs)
    by_dataset: dict[str, dict[Method, list[Run]]] = {}
    for run in runs:
        by_dataset.setdefault(run.dataset, {}).setdefault(run.method, []).append(run)
    out = {}
    for dataset, methods in sorted(by_dataset.items()):
        bands = {}
        # the tables' headings, so that two methods of one plain label (another setting) stay two lines
        labels = column_labels(sorted(methods, key=method_order))
        for m, label in labels.items():
            rows = [row for run in methods[m] for row in run.history]
            bands[f"{label} ({seed_note(rows)})"] = interval_band(rows)
        level = levels.get(dataset)
        out[dataset] = DatasetCurves(bands, None if level is None else level.level)
    return out


def ylabel(dataset: str) -> str:
    """The score axis: AntMaze's normalised score is its success rate x 100."""
    return "success (%)" if parse_spec(dataset).family == "antmaze" else "normalised score"


def learning_curves(runs: Sequence[Run], out_dir: Path) -> list[Path]:
    """One PNG per dataset: score against updates, per method its mean and 95% interval over seeds, and the data's
    own level as a dashed line where the runs recorded it."""
    return [plot_bands(c.bands, out_dir / "curves" / f"{parse_spec(dataset).slug}.png", f"{dataset}\n{INTERVAL}",
                       data_level=c.level, ylabel=ylabel(dataset))
            for dataset, c in dataset_curves(runs).items()]


def robustness_figures(pairs: Sequence[tuple[Run, Any]], out_dir: Path) -> list[Path]:
    """raorl.robustness's Figure-2 plots (and mass x friction heatmaps), one per dataset, lines per method."""
    from raorl.robustness import plot_mass_friction_heatmap, plot_robustness

    paths = []
    by_dataset: dict[str, list[Any]] = {}
    for run, rec in pairs:
        # one line per method (pooling its runs' seeds), labelled as in the tables
        label = run.method.label()
        by_dataset.setdefault(run.dataset, []).append(dataclasses.replace(rec, run=label, run_dir=label))
    plots: list[tuple[str, Callable[[Any], bool], Callable[..., Any]]] = [
        ("", lambda r: r.condition.magnitude is not None, plot_robustness),
        ("_mass_friction", lambda r: r.condition.perturbation == "mass_friction", plot_mass_friction_heatmap)]
    for dataset, records in sorted(by_dataset.items()):
        for suffix, keep, plot in plots:
            chosen = [r for r in records if keep(r)]
            if chosen:
                path = out_dir / "robustness" / f"{parse_spec(dataset).slug}{suffix}.png"
                path.parent.mkdir(parents=True, exist_ok=True)
                plot(chosen, path)
                paths.append(path)
    return paths
