"""A sweep spec: the YAML (or the sweep.json a sweep writes) read into :class:`SweepSpec`.

The spec declares no training field of its own: every trial's budget is a :class:`raorl.commands.train.TrainConfig`
(the spec's top-level ``steps``, ``seeds``, ... are its fields, :data:`SHARED_FIELDS`), a grid lists
values of TrainConfig's dataset, algo, adversary, eps and alpha, and a robustness entry is a
:class:`raorl.robustness_grid.RobustnessGrid`. :mod:`raorl.validation` checks them all.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import pydantic

from raorl.robustness_grid import RobustnessGrid
from raorl.commands.train import Algorithm, RadiusUnit, TrainConfig
from raorl.validation import (
    RULES,
    AtLeastOne,
    Distinct,
    NonEmpty,
    UnitInterval,
    check_fields,
    jsonable,
    parse,
    read_yaml,
    unknown_field,
)

SPEC_FILE = "sweep.json"
"""The spec a sweep last ran with, written into its output directory (``raorl report`` reads the grid from it)."""

SHARED_FIELDS: tuple[str, ...] = ("steps", "seeds", "seed", "batch_size", "eval_every", "eval_episodes", "set", "profile")
"""The TrainConfig fields a spec writes at its top level, the same for every trial. ``seeds`` counts the
seeds of every configuration, which ``seeds_per_trial`` splits into trials; ``set`` comes before a grid's."""


@dataclass(frozen=True)
class GridSpec:
    """One cross product of the sweep: datasets x algorithms x adversary x eps x alpha (values of
    the TrainConfig fields dataset, algo, adversary, eps and alpha)."""

    __pydantic_config__ = RULES

    datasets: Distinct[str]
    """Dataset ids or paths (raorl/hopper/medium-v0, hopper-medium-v2, a .hdf5 file, a Minari id)."""
    algorithms: Distinct[Algorithm]
    """Base algorithms."""
    adversary: Distinct[bool] = (True,)
    """Train with the relaxed state adversary (true), the base algorithm (false), or both."""
    eps: Distinct[UnitInterval | None] = (None,)
    """Adversary radii (fractions of eps_unit); null = the per-dataset default of configs/."""
    eps_unit: RadiusUnit | None = None
    """What this grid's eps values are fractions of: state_change (mean |s'-s|, the paper's) or state_std;
    null = configs/' default (state_change)."""
    alpha: Distinct[UnitInterval | None] = (None,)
    """Relaxation weights of the clean target (paper Eq. 7); null = the per-dataset default."""
    set: tuple[str, ...] = ()
    """Algorithm overrides key=value for this grid, after the sweep's own `set`."""
    steps: AtLeastOne | None = None
    """This grid's budget in updates per seed; null = the spec's `steps`."""
    batch_size: AtLeastOne | None = None
    """This grid's minibatch size; null = the spec's `batch_size` (e.g. RORL's 256 beside ReBRAC's 1024)."""
    seeds: AtLeastOne | None = None
    """This grid's seeds per configuration, counted from the spec's `seed`; null = the spec's `seeds` (e.g. one
    dataset's cell raised to 5 seeds beside the others' 3, without renaming their trials)."""
    tag: Annotated[str, pydantic.StringConstraints(pattern=r"^[A-Za-z0-9._-]*$")] = ""
    """Suffix of this grid's trial names (letters, digits, '.', '_', '-'); needed when two grids would
    otherwise give the same names."""

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class RobustnessSpec(RobustnessGrid):
    """One robustness sweep (raorl.robustness.evaluate_robustness) run on matching trials after training.

    Give exactly one of `attack` (swept over `eps`) or `dynamics` (swept over `ratios`).
    """

    datasets: Annotated[tuple[str, ...], NonEmpty]
    """Datasets (as written in the grids) whose trials are evaluated."""
    algorithms: Annotated[tuple[Algorithm, ...], NonEmpty] = ("rebrac",)
    """Base algorithms whose trials are evaluated."""
    adversary: Annotated[tuple[bool, ...], NonEmpty] = (False, True)
    """Evaluate the trials with the adversary (true), without (false), or both."""

    @property
    def key(self) -> str:
        """Stable identity of this sweep, recorded in DONE when it has been evaluated."""
        return json.dumps(self.evaluate_kwargs(), sort_keys=True)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: grids of trials sharing one budget, and robustness sweeps run after training."""

    __pydantic_config__ = RULES

    name: str
    """Name of the sweep (the default output directory is runs/sweeps/<name>)."""
    grids: Annotated[tuple[GridSpec, ...], NonEmpty]
    """Cross products of trials; their union is the sweep."""
    train: TrainConfig = TrainConfig()
    """What every trial shares: the :data:`SHARED_FIELDS` (the spec's top level); the grids fill in the rest."""
    seeds_per_trial: AtLeastOne | None = None
    """Seeds trained together (vmapped) in one trial; null = all seeds in one trial (cheapest)."""
    robustness: tuple[RobustnessSpec, ...] = ()
    """Robustness sweeps to run on matching trials once they are trained."""
    save_critics: Literal["attacked", "all"] = "attacked"
    """Which trials commit their critic beside the actor: only those a min_q robustness entry covers
    (the attack needs it; a critic is twice an actor's size), or all."""
    final_episodes: AtLeastOne | None = None
    """Episodes of a final evaluation of each trial's agent files once trained (CORL's 100 on AntMaze), recorded in
    DONE's ``final`` (the seed's score where a report reads finals); null = none (the last training evaluation)."""

    def __post_init__(self) -> None:
        check_fields(self)


def resolve_spec_path(config: str | Path) -> Path:
    """A spec file, or the name of a shipped one (``cpu_protocol`` -> configs/sweeps/cpu_protocol.yaml)."""
    path = Path(config)
    if path.exists():
        return path
    shipped = Path(str(resources.files("raorl") / "configs" / "sweeps" / f"{path.stem}.yaml"))
    if path.suffix in ("", ".yaml") and path.parent == Path(".") and shipped.exists():
        return shipped
    raise FileNotFoundError(f"sweep spec {config}: no such file (shipped specs: {', '.join(shipped_specs())})")


def shipped_specs() -> list[str]:
    """Names of the specs in configs/sweeps/."""
    folder = resources.files("raorl") / "configs" / "sweeps"
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_sweep_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec (YAML, or a sweep's sweep.json); errors name the file and the field."""
    path = resolve_spec_path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        return parse(SweepSpec, data, str(path))  # the error: not a mapping
    keys = _spec_keys()
    unknown = [k for k in data if k not in keys]
    if unknown:
        raise unknown_field(str(path), unknown[0], keys)
    train = parse(TrainConfig, {k: v for k, v in data.items() if k in SHARED_FIELDS}, str(path))
    return parse(SweepSpec, {**{k: v for k, v in data.items() if k not in SHARED_FIELDS}, "train": train}, str(path))


def spec_record(spec: SweepSpec) -> dict[str, Any]:
    """The spec as :func:`load_sweep_spec` reads it back: the YAML's layout, every field written out."""
    record = jsonable(spec)
    shared = record.pop("train")
    return {key: shared[key] if key in SHARED_FIELDS else record[key] for key in _spec_keys()}


def _spec_keys() -> list[str]:
    """A spec's top-level keys: SweepSpec's fields, with ``train`` written as the shared TrainConfig fields."""
    names = [f.name for f in dataclasses.fields(SweepSpec)]
    at = names.index("train")
    return [*names[:at], *SHARED_FIELDS, *names[at + 1:]]
