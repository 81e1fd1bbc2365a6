"""The paper's reference numbers, read once from ``configs/paper/results.yaml`` into typed tables."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import yaml
from annotated_types import MaxLen, MinLen

from raorl.validation import RULES, parse

Cell = tuple[float, float | None]
"""(mean, std) of a score; std None where the paper prints a single number."""
Task = tuple[str, str]
"""(family, level), e.g. ("hopper", "medium-expert")."""
Table = dict[Task, dict[str, Cell]]
"""task -> method label -> cell."""

RESULTS_FILE = "configs/paper/results.yaml"


@dataclass(frozen=True)
class PaperResults:
    """The paper's Table 1 (MuJoCo rows), Table 2 left (IQL ablation) and Table 2 right (attack curve)."""

    table1: Table
    iql_ablation: Table
    attack_dataset: Task
    """The dataset of the paper's attack table."""
    attack_raorl: dict[float, float]
    """Attack radius (x state std) -> RAORL's score under the critic-guided attack."""
    attack_others: dict[str, dict[float, float]]
    """Method label (RORL-10, RORL-2) -> attack radius -> its score in the same table."""

    def attack_columns(self) -> dict[str, dict[float, float]]:
        """Every method of the paper's attack table: label -> radius -> score."""
        return {"RAORL": self.attack_raorl, **self.attack_others}


CellData = Annotated[tuple[float, ...], MinLen(1), MaxLen(2)]
"""A cell as the file writes it: [mean] or [mean, std]."""
TableData = dict[str, dict[str, dict[str, CellData]]]
"""family -> level -> method -> cell."""


@dataclass(frozen=True)
class _AttackData:
    __pydantic_config__ = RULES

    dataset: tuple[str, str]
    """[family, level] of the paper's attack table."""
    RAORL: dict[float, float]
    """Attack radius -> RAORL's score."""
    RORL: dict[int, dict[float, float]] | None = None
    """Ensemble size n -> attack radius -> RORL-n's score (the paper's baseline columns)."""


@dataclass(frozen=True)
class _ResultsFile:
    """The layout of configs/paper/results.yaml."""

    __pydantic_config__ = RULES

    table1: TableData
    iql_ablation: TableData
    attack: _AttackData


def _table(data: TableData) -> Table:
    return {(family, level): {m: (c[0], c[1] if len(c) == 2 else None) for m, c in methods.items()}
            for family, levels in data.items() for level, methods in levels.items()}


def parse_results(data: Any, source: str) -> PaperResults:
    """The tables of a parsed results file (:func:`raorl.validation.parse`: errors name ``source`` and the field)."""
    f = parse(_ResultsFile, data, source)
    return PaperResults(table1=_table(f.table1), iql_ablation=_table(f.iql_ablation),
                        attack_dataset=f.attack.dataset, attack_raorl=dict(f.attack.RAORL),
                        attack_others={f"RORL-{n}": dict(v) for n, v in (f.attack.RORL or {}).items()})


@functools.cache
def paper_results() -> PaperResults:
    """The shipped results file, parsed once."""
    path = resources.files("raorl") / RESULTS_FILE
    return parse_results(yaml.safe_load(path.read_text()), str(Path("raorl") / RESULTS_FILE))
