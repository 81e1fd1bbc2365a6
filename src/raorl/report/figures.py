"""The report's figures: learning curves per dataset, and the robustness plots of raorl.robustness."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from raorl.curves import plot_score_curves
from raorl.data.spec import parse as parse_spec
from raorl.report.learned import data_levels
from raorl.report.runs import Method, Run
from raorl.report.scores import method_order


def learning_curves(runs: Sequence[Run], out_dir: Path) -> list[Path]:
    """One PNG per dataset: normalised score against updates, mean over seeds ± std per method, and the data's
    own level (the bar the *Did the base algorithms learn?* table judges by) where the runs recorded it."""
    paths = []
    levels = data_levels(runs)
    by_dataset: dict[str, dict[Method, list[Run]]] = {}
    for run in runs:
        by_dataset.setdefault(run.dataset, {}).setdefault(run.method, []).append(run)
    for dataset, methods in sorted(by_dataset.items()):
        lines = {m.label(): [row for run in methods[m] for row in run.history] for m in sorted(methods, key=method_order)}
        level = levels.get(dataset)
        paths.append(plot_score_curves(lines, out_dir / "curves" / f"{parse_spec(dataset).slug}.png", dataset,
                                       data_level=None if level is None else level.level))
    return paths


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
