"""Figure 2 of the paper: score against perturbation magnitude, and mass x friction heatmaps."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from raorl import stats
from raorl.robustness.records import RobustnessRecord, as_records, group_by
from raorl.robustness_grid import ATTACKS


BAND_REPS = 5_000
"""Bootstrap resamples of each point's band (a figure needs less precision than a table's interval)."""


def seed_curve(records: Sequence[RobustnessRecord]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(magnitudes, mean over seeds, low, high): the per-seed mean normalised score and the 95% bootstrap
    interval of its mean over seeds (:func:`raorl.stats.mean_interval`), sorted by magnitude.

    The curve of Figure 2: one run's records of one sweep.
    """
    by_x = group_by(records, lambda r: r.condition.magnitude)
    xs = sorted(by_x)
    bands = [stats.mean_interval((r.score_mean for r in by_x[x]), reps=BAND_REPS) for x in xs]
    return (np.array(xs, dtype=float), np.array([e.value for e in bands]),
            np.array([e.low for e in bands]), np.array([e.high for e in bands]))


def plot_robustness(results: Iterable[RobustnessRecord | str | Path], out_png: str | Path) -> Figure:
    """Normalised score against perturbation magnitude, one line per run with its bootstrap band.

    Figure 2 of the paper: the line is the mean over seeds, the band the 95% stratified bootstrap
    interval of that mean (the paper draws +-0.5 std). One panel per (task, sweep); results may come
    from several files (e.g. RAORL and ReBRAC runs). The mass x friction grid is left to
    :func:`plot_mass_friction_heatmap`.
    """
    records = [r for r in as_records(results) if r.condition.magnitude is not None]
    if not records:
        raise ValueError("no one-factor robustness results to plot")
    panels = group_by(records, lambda r: (r.env_id, r.condition.label))
    fig = Figure(figsize=(4.5 * len(panels), 3.6), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, ((env_id, label), panel) in zip(axes, sorted(panels.items())):
        for run_records in group_by(panel, lambda r: r.run_dir).values():
            x, mean, low, high = seed_curve(run_records)
            (line,) = ax.plot(x, mean, marker="o", label=run_records[0].run)
            ax.fill_between(x, low, high, color=line.get_color(), alpha=0.25)
        ax.set_title(f"{env_id}: {label}")
        ax.set_xlabel("eps (x state std)" if label.split()[0] in ATTACKS else "ratio to nominal")
        ax.set_ylabel("normalised score")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.savefig(out_png, dpi=120)
    return fig


def mass_friction_grid(records: Sequence[RobustnessRecord]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mass ratios, friction ratios, grid[i, j] = mean over seeds of the score at mass i, friction j).

    Cells without results are NaN.
    """
    masses = np.array(sorted({r.condition.mass_ratio for r in records}), dtype=float)
    frictions = np.array(sorted({r.condition.friction_ratio for r in records}), dtype=float)
    grid = np.full((len(masses), len(frictions)), np.nan)
    for (m, f), cell in group_by(records, lambda r: (r.condition.mass_ratio, r.condition.friction_ratio)).items():
        grid[np.searchsorted(masses, m), np.searchsorted(frictions, f)] = np.mean([r.score_mean for r in cell])
    return masses, frictions, grid


def plot_mass_friction_heatmap(results: Iterable[RobustnessRecord | str | Path], out_png: str | Path) -> Figure:
    """Mean normalised score over seeds on the mass x friction grid, one panel per (task, run)."""
    records = [r for r in as_records(results) if r.condition.perturbation == "mass_friction"]
    if not records:
        raise ValueError("no mass_friction robustness results to plot")
    panels = group_by(records, lambda r: (r.env_id, r.run_dir))
    grids = {key: mass_friction_grid(panel) for key, panel in panels.items()}
    finite = np.concatenate([g[2][np.isfinite(g[2])] for g in grids.values()])
    vmin, vmax = float(finite.min()), float(finite.max())
    fig = Figure(figsize=(4.8 * len(panels), 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (key, (masses, frictions, grid)) in zip(axes, grids.items()):
        image = ax.imshow(grid, origin="lower", cmap="viridis", vmin=vmin, vmax=vmax, aspect="auto")
        ax.set_xticks(range(len(frictions)), [f"{f:g}" for f in frictions])
        ax.set_yticks(range(len(masses)), [f"{m:g}" for m in masses])
        for (i, j), value in np.ndenumerate(grid):
            if np.isfinite(value):
                ax.text(j, i, f"{value:.0f}", ha="center", va="center", fontsize=7, color="w")
        ax.set_xlabel("friction ratio")
        ax.set_ylabel("mass ratio")
        ax.set_title(f"{key[0]}: {panels[key][0].run}")
    fig.colorbar(image, ax=list(axes), label="normalised score")
    fig.savefig(out_png, dpi=120)
    return fig
