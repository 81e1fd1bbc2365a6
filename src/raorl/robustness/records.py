"""Robustness results: the condition a point was evaluated at, its record, and the files that hold them.

Points are appended one by one to ``points.jsonl`` (so an interrupted evaluation resumes);
``results.json`` and ``results.csv`` hold every point of a directory once an evaluation finishes.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, Literal

from raorl.checkpoint import atomic_write_bytes
from raorl.jsonl import append_rows, read_rows, write_rows
from raorl.markdown import count
from raorl.robustness.attacks import AttackConfig
from raorl.robustness_grid import ATTACKS, DEFAULT_ATTACK_STEPS, DYNAMICS, Attack, AttackOrder, Dynamics
from raorl.validation import RULES, AtLeastOne, ConfigError, NonNegative, Positive, check_fields, parse

CONDITION_FIELDS: tuple[str, ...] = ("perturbation", "eps", "mass_ratio", "friction_ratio", "gravity_ratio",
                                      "attack_order", "attack_steps")
"""The Condition fields a row holds inline (:meth:`RobustnessRecord.to_row`)."""

POINTS_FILE = "points.jsonl"
RESULTS_JSON = "results.json"
RESULTS_CSV = "results.csv"


class ResultsError(ValueError):
    """A robustness results file that cannot be read; the message names the file and the field."""


_RATIOS_USED: dict[str, tuple[str, ...]] = {"mass": ("mass",), "friction": ("friction",), "gravity": ("gravity",),
                                            "mass_friction": ("mass", "friction")}
"""The simulator ratios each changed-dynamics perturbation sets (an attack sets none)."""


@dataclass(frozen=True)
class Condition:
    """One perturbation setting at which an agent is evaluated (a point of a robustness sweep)."""

    __pydantic_config__ = RULES

    perturbation: Literal[Attack, Dynamics]
    """One of ATTACKS (observation attack) or DYNAMICS (changed simulator parameters)."""
    eps: NonNegative = 0.0
    """Attack radius in units of the dataset's state std (0 for dynamics)."""
    mass_ratio: Positive = 1.0
    """Factor on every body mass."""
    friction_ratio: Positive = 1.0
    """Factor on every geom friction coefficient."""
    gravity_ratio: Positive = 1.0
    """Factor on the gravity vector."""
    attack_order: AttackOrder | None = None
    """first or zero for min_q / action_diff; None for random and for dynamics."""
    attack_steps: AtLeastOne | None = None
    """Gradient steps of a first-order attack; None otherwise."""

    def __post_init__(self) -> None:
        check_fields(self)
        # a field the perturbation does not use would be silently applied (ratios) or split one experiment's
        # resume keys in two (order, steps): refuse it
        ratios = {"mass": self.mass_ratio, "friction": self.friction_ratio, "gravity": self.gravity_ratio}
        used = _RATIOS_USED.get(self.perturbation, ())
        if off := [f"{k}_ratio={v:g}" for k, v in ratios.items() if k not in used and v != 1.0]:
            raise ValueError(f"{self.perturbation}: {', '.join(off)} does not belong to this perturbation (must be 1)")
        if self.perturbation in DYNAMICS:
            if self.eps != 0.0 or self.attack_order is not None or self.attack_steps is not None:
                raise ValueError(f"{self.perturbation}: eps, attack_order and attack_steps belong to observation "
                                 "attacks")
        elif self.perturbation == "random" and self.attack_order is not None:
            raise ValueError("random: the random attack has no attack_order")
        if self.attack_steps is not None and (self.attack_order == "zero" or self.perturbation == "random"):
            raise ValueError(f"{self.perturbation}: attack_steps belongs to first-order attacks")

    @property
    def magnitude(self) -> float | None:
        """The swept value of a one-factor sweep (eps or the ratio); None on the mass x friction grid."""
        return {
            "mass": self.mass_ratio,
            "friction": self.friction_ratio,
            "gravity": self.gravity_ratio,
            "mass_friction": None,
        }.get(self.perturbation, self.eps)

    @property
    def label(self) -> str:
        """Human-readable name of the sweep this point belongs to (a plot panel title)."""
        if self.attack_order is None:
            return self.perturbation
        # sweeps of other step counts are other attacks, so they get curves of their own
        steps = "" if self.attack_steps in (None, DEFAULT_ATTACK_STEPS) else f", {count(self.attack_steps, 'step')}"
        return f"{self.perturbation} ({self.attack_order} order{steps})"

    def attack(self) -> AttackConfig | None:
        if self.perturbation not in ATTACKS:
            return None
        return AttackConfig(self.perturbation, self.attack_order or "first", self.attack_steps or DEFAULT_ATTACK_STEPS)


@dataclass(frozen=True)
class RobustnessRecord:
    """The evaluation of one agent at one condition."""

    __pydantic_config__ = RULES

    run: str
    """Run name (Agent.name)."""
    run_dir: str
    """Run directory of the agent."""
    algorithm: str
    """Base algorithm of the run."""
    seed: int
    """Training seed of the agent."""
    env_id: str
    """Gymnasium task evaluated in."""
    condition: Condition
    """The perturbation."""
    episodes: int
    """Number of evaluation episodes."""
    eval_seed: int
    """Episode i was reset with eval_seed + i; the attack keys derive from it too."""
    max_episode_steps: int | None
    """Episode length cap passed to gymnasium.make (None: the task's own time limit)."""
    returns: tuple[float, ...]
    """Undiscounted return of every episode."""
    return_mean: float
    return_std: float
    score_mean: float
    """Mean D4RL-normalised score of the episodes."""
    score_std: float
    weights_id: str | None = None
    """Digest of the agent's weights (Agent.weights_id); None in points written before it was recorded."""

    @property
    def key(self) -> tuple[Any, ...]:
        """What makes two records the same point: a restart skips a point whose key is on disk (unless the agent's
        weights have changed since, :meth:`stale_for`)."""
        return (self.run_dir, self.seed, self.condition, self.episodes, self.eval_seed, self.max_episode_steps)

    def stale_for(self, weights_id: str | None) -> bool:
        """Whether this point was computed with other weights than ``weights_id`` (unknown on either side: no)."""
        return self.weights_id is not None and weights_id is not None and self.weights_id != weights_id

    def to_row(self) -> dict[str, Any]:
        """A flat dict (condition fields inlined, the derived magnitude added) for JSON and CSV."""
        row = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "condition"}
        row.update(asdict(self.condition), magnitude=self.condition.magnitude, returns=list(self.returns))
        return row

    @classmethod
    def from_row(cls, row: Mapping[str, Any], source: str) -> RobustnessRecord:
        """Inverse of :meth:`to_row`, checked by :func:`raorl.validation.parse`; ``source`` (file and line) goes into
        every error message."""
        if not isinstance(row, Mapping):
            raise ResultsError(f"{source}: expected a record (an object), got {type(row).__name__}")
        data = {k: v for k, v in row.items() if k not in CONDITION_FIELDS and k != "magnitude"}
        data["condition"] = {k: row[k] for k in CONDITION_FIELDS if k in row}
        try:
            return parse(cls, data, source)
        except ConfigError as err:
            raise ResultsError(str(err)) from None


def append_point(path: Path, record: RobustnessRecord) -> None:
    append_rows(path, [record.to_row()])


def write_points(path: Path, records: Sequence[RobustnessRecord]) -> None:
    """Replace a points.jsonl with ``records``, atomically: an interruption leaves the old file or the new one."""
    write_rows(path, [r.to_row() for r in records])


def read_points(path: Path, repair: bool = False) -> list[RobustnessRecord]:
    """Records of a points.jsonl; a last line cut short by an interruption is skipped (and with
    ``repair`` removed from the file, so the next append starts on a fresh line)."""
    rows, cut = read_rows(path, error=ResultsError)
    records = [RobustnessRecord.from_row(row, f"{path}:{number}") for number, row in rows]
    if cut and repair:
        write_points(path, records)
    return records


def write_results(records: Sequence[RobustnessRecord], out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``results.json`` (list of rows) and ``results.csv`` (same rows without per-episode returns)."""
    out_dir = Path(out_dir)
    rows = [r.to_row() for r in records]
    json_path, csv_path = out_dir / RESULTS_JSON, out_dir / RESULTS_CSV
    atomic_write_bytes(json_path, (json.dumps(rows, indent=1) + "\n").encode())
    columns = [
        "run", "run_dir", "algorithm", "seed", "env_id", "perturbation", "attack_order", "attack_steps",
        "magnitude", "eps", "mass_ratio", "friction_ratio", "gravity_ratio", "episodes", "eval_seed",
        "max_episode_steps", "return_mean", "return_std", "score_mean", "score_std",
    ]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_bytes(csv_path, buf.getvalue().encode())
    return json_path, csv_path


def load_results(paths: Iterable[str | Path]) -> list[RobustnessRecord]:
    """Merge result files: ``results.json``, ``points.jsonl`` or an output directory (its points).

    A point present in several files is kept once, from the file given last.
    """
    merged: dict[tuple[Any, ...], RobustnessRecord] = {}
    for path in map(Path, paths):
        if path.is_dir():
            path = path / POINTS_FILE if (path / POINTS_FILE).exists() else path / RESULTS_JSON
        if not path.exists():
            raise ResultsError(f"{path}: no such results file")
        if path.suffix == ".jsonl":
            records = read_points(path)
        else:
            try:
                rows = json.loads(path.read_text(encoding="utf-8"))
            except json.JSONDecodeError as err:
                raise ResultsError(f"{path}: not JSON ({err.msg} at line {err.lineno})") from err
            if not isinstance(rows, list):
                raise ResultsError(f"{path}: expected a list of records")
            records = [RobustnessRecord.from_row(row, f"{path}[{i}]") for i, row in enumerate(rows)]
        for record in records:
            merged.pop(record.key, None)
            merged[record.key] = record
    return list(merged.values())


def as_records(results: Iterable[RobustnessRecord | str | Path]) -> list[RobustnessRecord]:
    """Records given directly, or read from the files and directories given (:func:`load_results`)."""
    items = list(results)
    paths = [r for r in items if not isinstance(r, RobustnessRecord)]
    return [r for r in items if isinstance(r, RobustnessRecord)] + load_results(paths)


def group_by(records: Iterable[RobustnessRecord], key: Callable[[RobustnessRecord], Any]) -> dict[Any, list[RobustnessRecord]]:
    """Records by ``key``, in first-seen order."""
    groups: dict[Any, list[RobustnessRecord]] = {}
    for record in records:
        groups.setdefault(key(record), []).append(record)
    return groups
