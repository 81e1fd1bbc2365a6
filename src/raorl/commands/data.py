"""``raorl data info|list|build|doc``: inspect, list, build and document datasets."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro

from raorl.commands.train import TaskFlags

Pos = tyro.conf.Positional


@dataclass(frozen=True)
class DataInfoArgs:
    """Print transitions, episodes, sizes, returns and the state-difference scale of a dataset (AntMaze: also
    the success rate on the evaluation goal and the maze coverage)."""

    name: Pos[str]
    """Dataset id or path (raorl/hopper/medium-v0, hopper-medium-v2, antmaze-umaze-v2, a .hdf5 file, a Minari id)."""
    download: bool = False
    """Let Minari download a remote dataset first (needs a network)."""
    task: tyro.conf.OmitArgPrefixes[TaskFlags] = TaskFlags()
    """The task of one's own data (--env-id, --ref-min-score, --ref-max-score)."""


@dataclass(frozen=True)
class DataListArgs:
    """List every known dataset id and whether it is present locally."""


@dataclass(frozen=True)
class DataBuildArgs:
    """Build a raorl/<task>/<level>-v0 dataset from the shipped behaviour policies (Minari format): MuJoCo
    locomotion (D4RL's Gym-MuJoCo recipe) or AntMaze (the goal-reaching ant steered by the waypoint planner)."""

    dataset_id: Pos[str]
    """Id to build, e.g. raorl/hopper/medium-v0, raorl/hopper/medium-small-v0 or raorl/antmaze/umaze-diverse-v0."""
    seed: int = 0
    """Seed of resets and action noise; the same id and seed give the same dataset."""
    overwrite: bool = False
    """Rebuild even if the dataset exists."""


@dataclass(frozen=True)
class DataDocArgs:
    """Regenerate docs/datasets.md: our datasets beside D4RL's published figures."""

    out: Path = Path("docs/datasets.md")
    """Markdown file to write."""
    small: bool = False
    """Document the -small variants instead of the full datasets (quick)."""
