"""``raorl robustness``: one robustness sweep (raorl.robustness_grid) over the run directories given;
``raorl offline-robustness``: the dataset-only scores of raorl.robustness.offline."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import tyro

from raorl.commands.flags import REQUIRED, Maybe, left_out
from raorl.robustness_grid import DEFAULT_ATTACK_STEPS, DEFAULT_EPS, RobustnessGrid
from raorl.validation import RULES, AtLeastOne, NonEmpty, NonNegative, check_fields


@dataclass(frozen=True)
class RobustnessArgs(RobustnessGrid):
    """Evaluate trained runs under observation attacks or changed dynamics; write results and plots."""

    runs: Annotated[tyro.conf.Positional[tuple[Path, ...]], NonEmpty, REQUIRED]
    """One or more run directories written by `raorl train`."""
    out: Path = Path("results/robustness")
    """Directory for results (JSON, CSV) and plots; a rerun computes only missing points."""
    workers: int = 1
    """Parallel worker processes."""
    redo: bool = False
    """Compute this sweep's points again even where `out` has them (results the evaluation code has since
    changed); the directory's other points stay."""


@dataclass(frozen=True)
class OfflineRobustnessArgs:
    """Score trained runs' robustness from a dataset alone (no simulator): under the min-Q attack on dataset
    states, the critic's value drop Q(s, pi(s)) - Q(s, pi(s~)) and the action change |pi(s~) - pi(s)|."""

    __pydantic_config__ = RULES

    runs: Annotated[tyro.conf.Positional[tuple[Path, ...]], NonEmpty, REQUIRED]
    """One or more run directories written by `raorl train` (with their critics)."""
    dataset: Annotated[Maybe[str], left_out("each run's own")] = None
    """Dataset whose states are attacked (e.g. the logs of the machine you deploy on)."""
    eps: Annotated[tuple[NonNegative, ...], NonEmpty] = DEFAULT_EPS[1:]
    """Attack radii, x the training dataset's state std per dimension (the robustness sweeps' nonzero radii)."""
    states: AtLeastOne = 5000
    """Dataset states scored per run (drawn without replacement)."""
    attack_steps: AtLeastOne = DEFAULT_ATTACK_STEPS
    """Signed-gradient steps of the min-Q attack."""
    seed: int = 0
    """Seed of the state sample."""

    def __post_init__(self) -> None:
        check_fields(self)
