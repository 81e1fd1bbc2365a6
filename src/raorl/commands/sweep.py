"""``raorl sweep``: which grid, where its trials go and how they run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import tyro


@dataclass(frozen=True)
class SweepArgs:
    """Run a grid of training (and robustness) trials from a YAML spec on Ray Tune; rerun to resume."""

    config: tyro.conf.Positional[str]
    """Sweep spec: a YAML file, or the name of one shipped in configs/sweeps/ (e.g. cpu_protocol)."""
    out: Path | None = None
    """Output directory; default runs/sweeps/<spec name>."""
    address: str | None = None
    """Address of a running Ray cluster; default: start Ray on this machine."""
    max_concurrent: int | None = None
    """Most trials running at once; default: one per free CPU."""
    backend: Literal["ray", "local"] = "ray"
    """ray: Ray Tune, one CPU per trial; local: one trial after another in this process (no Ray)."""
    status: bool = False
    """Only print which trials are done, partial and pending (a running or partial trial with its last logged speed
    and the time its remaining updates take at that speed)."""
    only: tuple[str, ...] = ()
    """Run only the trials whose names match these shell patterns (e.g. 'hopper-medium-expert*__s0'), in the patterns' order."""
