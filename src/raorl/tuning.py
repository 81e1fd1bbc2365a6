"""A hyperparameter profile's tuning grid: every trial scored by the selection rule, the choice per dataset, the table.

The rule (written into ``configs/sweeps/rebrac_cpu_tuning.yaml`` before its runs): per dataset,
the (actor_bc, critic_bc) whose trial has the highest mean normalised score over its last
:data:`LAST_EVALS` evaluations; a tie (within :data:`TIE` points) goes to the smaller actor_bc.
Only finished trials take part; a dataset whose grid is incomplete is shown but not selected.
``raorl tuning RESULTS_DIR --out docs/tuning.md`` writes the table and the YAML lines of the profile.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from raorl.data.spec import parse as parse_spec
from raorl.markdown import updates

LAST_EVALS = 3
TIE = 0.1


@dataclass(frozen=True)
class Cell:
    """One tuning trial: its dataset, the penalties it ran with and its score by the rule."""

    dataset: str
    actor_bc: float
    critic_bc: float
    score: float
    """Mean normalised score over the last LAST_EVALS evaluations (over seeds too, if several)."""
    final: float
    """Normalised score at the last evaluation."""
    step: int
    """Updates done."""
    done: bool
    """The trial finished (its DONE marker exists)."""


def read_cells(results_dir: Path) -> list[Cell]:
    """Every trial under ``results_dir`` with at least LAST_EVALS evaluations."""
    from raorl.report import find_runs

    cells = []
    for run in find_runs(Path(results_dir)):
        rows = run.history
        steps = sorted({int(r["step"]) for r in rows})
        if len(steps) < LAST_EVALS:
            continue
        algo = json.loads((run.run_dir / "config.json").read_text())["algo"]
        last = [r["score_mean"] for r in rows if int(r["step"]) in steps[-LAST_EVALS:]]
        final = [r["score_mean"] for r in rows if int(r["step"]) == steps[-1]]
        cells.append(Cell(run.dataset, float(algo["actor_bc"]), float(algo["critic_bc"]), float(np.mean(last)),
                          float(np.mean(final)), steps[-1], (run.run_dir / "DONE").exists()))
    return cells


def select(cells: list[Cell], grid_size: int) -> dict[str, Cell]:
    """The chosen cell of every dataset whose ``grid_size`` trials have all finished (rule in the module doc)."""
    by_dataset: dict[str, list[Cell]] = defaultdict(list)
    for c in cells:
        by_dataset[c.dataset].append(c)
    chosen = {}
    for dataset, group in by_dataset.items():
        done = [c for c in group if c.done]
        if len(done) < grid_size:
            continue
        best = max(c.score for c in done)
        chosen[dataset] = min((c for c in done if c.score >= best - TIE), key=lambda c: c.actor_bc)
    return chosen


def _order(dataset: str) -> tuple[str, int]:
    spec = parse_spec(dataset)
    levels = ("medium", "medium-replay", "medium-expert")
    return spec.family or dataset, levels.index(spec.level) if spec.level in levels else len(levels)


def table(cells: list[Cell]) -> str:
    """Markdown: one row per dataset, one column per actor_bc (score by the rule, final score), the choice."""
    from raorl import algos

    values = sorted({c.actor_bc for c in cells})
    grid = {(c.dataset, c.actor_bc): c for c in cells}
    chosen = select(cells, len(values))
    lines = ["| dataset | critic_bc | " + " | ".join(f"actor_bc {v:g}" for v in values)
             + " | selected | CORL's (d4rl-1m) |",
             "|---|---:|" + "---:|" * len(values) + "---:|---:|"]
    for dataset in sorted({c.dataset for c in cells}, key=_order):
        row = [f"`{dataset}`", f"{next(c.critic_bc for c in cells if c.dataset == dataset):g}"]
        for v in values:
            c = grid.get((dataset, v))
            if c is None:
                row.append("")
            else:
                mark = "**" if chosen.get(dataset) == c else ""
                pending = "" if c.done else f" (at {updates(c.step)})"
                row.append(f"{mark}{c.score:.1f}{mark} / {c.final:.1f}{pending}")
        pick = chosen.get(dataset)
        corl = algos.get_config("rebrac", dataset, "d4rl-1m")
        row += [f"{pick.actor_bc:g}" if pick else "pending", f"{corl.actor_bc:g}"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def profile_yaml(cells: list[Cell]) -> str:
    """The ``profiles.cpu-60k.levels`` lines of each family's configs/rebrac/<family>.yaml for the chosen values."""
    chosen = select(cells, len({c.actor_bc for c in cells}))
    by_family: dict[str, list[str]] = defaultdict(list)
    for dataset, c in sorted(chosen.items(), key=lambda kv: _order(kv[0])):
        spec = parse_spec(dataset)
        by_family[spec.family or dataset].append(f"      {spec.level}: {{actor_bc: {c.actor_bc:g}}}")
    return "\n".join(f"# configs/rebrac/{family}.yaml\nprofiles:\n  cpu-60k:\n    levels:\n" + "\n".join(rows)
                     for family, rows in by_family.items())
