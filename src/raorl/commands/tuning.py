"""``raorl tuning``: the tuning sweep to score and where its table goes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro


@dataclass(frozen=True)
class TuningArgs:
    """Score a tuning sweep's trials by the selection rule and print (or write) the grid table."""

    results_dir: tyro.conf.Positional[Path]
    """The sweep's output directory (e.g. results/rebrac_cpu_tuning)."""
    out: Path | None = None
    """Markdown file (e.g. docs/tuning.md): its block between the raorl tuning markers is replaced, or a
    new file is written; default: print."""
