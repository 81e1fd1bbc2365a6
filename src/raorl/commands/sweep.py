"""``raorl sweep``: which grid, where its trials go and how they run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import tyro

from raorl.commands.flags import Maybe, left_out


@dataclass(frozen=True)
class SweepArgs:
    """Run a grid of training (and robustness) trials from a YAML spec on Ray Tune; rerun to resume."""

    config: tyro.conf.Positional[str]
    """Sweep spec: a YAML file, or the name of one shipped in configs/sweeps/ (e.g. cpu_protocol)."""
    out: Annotated[Maybe[Path], left_out("runs/sweeps/<spec name>")] = None
    """Output directory."""
    address: Annotated[Maybe[str], left_out("start Ray on this machine")] = None
    """Address of a running Ray cluster."""
    max_concurrent: Annotated[Maybe[int], left_out("one per free CPU")] = None
    """Most trials running at once."""
    backend: Literal["ray", "local"] = "ray"
    """ray: Ray Tune, one CPU per trial; local: one trial after another in this process (no Ray)."""
    status: bool = False
    """Only print which trials are done, partial and pending (a running or partial trial with its last logged speed
    and the time its remaining updates take at that speed)."""
    only: Annotated[tuple[str, ...], left_out("every trial")] = ()
    """Run only the trials whose names match these shell patterns (e.g. 'hopper-medium-expert*__s0'), in the patterns' order."""
    until: Annotated[Maybe[int], left_out("each trial's own steps")] = None
    """Stop each trial's training once this many updates are done (a multiple of eval_every), resumable: a budget
    fixed in stages, as a pilot's rule reads its runs at 200k, 300k, ... A rerun without it goes on to the spec's steps."""
