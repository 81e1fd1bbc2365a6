"""Learning curves: normalised score against updates, the mean over seeds with a ± std band per line.

The one plotter behind each run's ``learning_curve.png`` (``raorl train``) and the report's
per-dataset figures (``raorl report``, one line per method).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure


def plot_score_curves(lines: Mapping[str, Iterable[Mapping[str, Any]]], path: Path, title: str,
                      data_level: float | None = None) -> Path:
    """One line per label from its metrics.jsonl rows (``step``, ``score_mean``, any seeds), saved to ``path``;
    ``data_level`` (the training data's own normalised level) as a dashed horizontal line."""
    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.subplots()
    for label, history in lines.items():
        rows = list(history)
        steps = sorted({int(r["step"]) for r in rows})
        vals = [[float(r["score_mean"]) for r in rows if int(r["step"]) == s] for s in steps]
        mean, std = np.array([np.mean(v) for v in vals]), np.array([np.std(v) for v in vals])
        (line,) = ax.plot(steps, mean, label=label)
        ax.fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.2)
    if data_level is not None:
        ax.axhline(data_level, color="0.4", linestyle="--", linewidth=1, label=f"the data's level ({data_level:.1f})")
    ax.set_xlabel("updates")
    ax.set_ylabel("normalised score")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
