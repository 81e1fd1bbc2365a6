"""``raorl robustness``: one robustness sweep (raorl.robustness_grid) over the run directories given."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro

from raorl.robustness_grid import RobustnessGrid


@dataclass(frozen=True)
class RobustnessArgs(RobustnessGrid):
    """Evaluate trained runs under observation attacks or changed dynamics; write results and plots."""

    runs: tyro.conf.Positional[tuple[Path, ...]]
    """One or more run directories written by `raorl train`."""
    out: Path = Path("results/robustness")
    """Directory for results (JSON, CSV) and plots; a rerun computes only missing points."""
    workers: int = 1
    """Parallel worker processes."""
    redo: bool = False
    """Compute this sweep's points again even where `out` has them (results the evaluation code has since
    changed); the directory's other points stay."""
