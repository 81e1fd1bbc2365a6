"""``raorl report``: where the result files are and where the tables go."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import tyro

from raorl.commands.flags import Maybe, left_out


ReadmePart = Literal["summary", "radius-advice"]
"""What a generated README block holds (ReportArgs.part)."""


@dataclass(frozen=True)
class ReportArgs:
    """Regenerate the paper's tables and figures (report.md, PNGs) from a sweep's result files."""

    results_dir: tyro.conf.Positional[Path]
    """Directory holding run directories (a sweep's output, or runs/), searched recursively."""
    out: Annotated[Maybe[Path], left_out("RESULTS_DIR/report")] = None
    """Output directory."""
    readme: Annotated[Maybe[Path], left_out("no markdown file is rewritten")] = None
    """Also rewrite the block between the lines `<!-- raorl report: start -->` and
    `<!-- raorl report: end -->` of this markdown file (e.g. README.md) with the sweep's progress, the
    claims, Table 1, the ablations, the compute and the attack tables; the rest of the file is kept."""
    block: Annotated[Maybe[str], left_out("the block `<!-- raorl report: start -->`")] = None
    """With --readme: rewrite the block between `<!-- raorl report BLOCK: start -->` and
    `<!-- raorl report BLOCK: end -->` instead, so one file can hold the blocks of several sweeps."""
    part: ReadmePart = "summary"
    """With --readme, what the block gets: summary (the progress, claims, tables and figure links above) or
    radius-advice (a radius study's few lines: on each dataset the radius that made ReBRAC degrade less under the
    min-Q attack without leaving the data's level, or that none did, and whether an offline score can choose eps)."""
    budgets: Annotated[tuple[int, ...], left_out("no budget rule")] = ()
    """A pilot's candidate budgets in updates (e.g. 200000 300000 400000): report.md gains a "Budget pilot" section
    with each seed's mean of its 3 evaluations up to each and the smallest at which every seed is above the data's
    level (raorl.report.pilot)."""
