"""``raorl eval``, ``raorl export`` and ``raorl upgrade``: commands that read trained run directories."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import tyro

from raorl.commands.flags import REQUIRED, Maybe, left_out
from raorl.commands.train import WeightsDtype
from raorl.validation import RULES, AtLeastOne, NonEmpty, check_fields

Pos = tyro.conf.Positional


@dataclass(frozen=True)
class EvalArgs:
    """Re-evaluate every seed of a trained run in its Gymnasium task."""

    __pydantic_config__ = RULES

    run_dir: Pos[Path]
    """Run directory written by `raorl train`."""
    episodes: AtLeastOne = 10
    """Episodes per seed."""
    seed: int = 12345
    """Seed of the first evaluation episode."""

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class ExportArgs:
    """Export each seed's actor to a file that runs with numpy alone (npz) or onnxruntime (onnx)."""

    run_dir: Pos[Path]
    """Run directory written by `raorl train`."""
    format: Literal["npz", "onnx"] = "npz"
    """Output format."""
    out: Annotated[Maybe[Path], left_out("RUN_DIR/export")] = None
    """Output directory."""


@dataclass(frozen=True)
class UpgradeArgs:
    """Bring run directories of earlier layouts to the current one: readable without their training state (runs with
    actor_seed*.safetensors), and with the data's own level in config.json (runs written before it was recorded)."""

    __pydantic_config__ = RULES

    runs: Annotated[tyro.conf.Positional[tuple[Path, ...]], NonEmpty, REQUIRED]
    """Run directories, or folders searched for run directories (any depth)."""
    weights_dtype: WeightsDtype = "float32"
    """Precision of the agent files; float32 reproduces the logged scores exactly, float16 halves the size."""
    critic: bool = True
    """Keep the critic where the training state still holds it."""

    def __post_init__(self) -> None:
        check_fields(self)
