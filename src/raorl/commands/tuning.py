"""``raorl tuning``: the tuning sweep to score and where its table goes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import tyro

from raorl.commands.flags import Maybe, left_out


@dataclass(frozen=True)
class TuningArgs:
    """Score a tuning sweep's trials by the selection rule and print (or write) the grid table."""

    results_dir: tyro.conf.Positional[Path]
    """The sweep's output directory (e.g. results/rebrac_cpu_tuning)."""
    out: Annotated[Maybe[Path], left_out("print the table")] = None
    """Markdown file (e.g. docs/tuning.md): its block between the raorl tuning markers is replaced, or a
    new file is written."""
