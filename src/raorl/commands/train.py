"""``raorl train``: the options of a training run, also the shared budget of a sweep's trials."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import tyro

from raorl.commands.flags import Maybe, left_out
from raorl.validation import RULES, AtLeastOne, UnitInterval, check_fields

RadiusUnit = Literal["state_change", "state_std"]
"""What the adversary's eps_scale is a fraction of, per state dimension (raorl.adversary.radius_scale)."""

WeightsDtype = Literal["float16", "float32"]
"""Precision of the weights in a run's agent files."""
Profile = Literal["auto", "d4rl-1m", "cpu-60k", "rorl-attack"]
"""Named hyperparameter sets of configs/ (raorl.algos.resolve_profile says what auto stands for)."""

DEFAULT_DATASET = "raorl/hopper/medium-small-v0"
"""The embedded default: 100k transitions of the shipped hopper medium policy, built in about a minute."""


Algorithm = Literal["rebrac", "td3bc", "iql", "sac_n", "rorl"]
"""Base algorithm: ReBRAC, TD3+BC, IQL, SAC-N, or RORL (SAC-N with conservative smoothing, the robust baseline)."""


@dataclass(frozen=True)
class TaskFlags:
    """The task of one's own data, for a file that names none (or to replace what it names)."""

    __pydantic_config__ = RULES

    env_id: Annotated[Maybe[str], left_out("the task the dataset's id, name or metadata names")] = None
    """Gymnasium id of the task the data come from (e.g. Hopper-v5): evaluation runs there, and the data's
    observation and action sizes are checked against it."""
    ref_min_score: Annotated[Maybe[float], left_out("the data's own, else scores are undiscounted returns")] = None
    """Return of a random policy on the task, for D4RL-normalised scores (with --ref-max-score)."""
    ref_max_score: Annotated[Maybe[float], left_out("the data's own, else scores are undiscounted returns")] = None
    """Return of an expert policy on the task, for D4RL-normalised scores (with --ref-min-score)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if (self.ref_min_score is None) != (self.ref_max_score is None):
            raise ValueError("give both --ref-min-score and --ref-max-score, or neither")
        if self.ref_min_score is not None and not self.ref_max_score > self.ref_min_score:
            raise ValueError(f"--ref-max-score {self.ref_max_score} must exceed --ref-min-score {self.ref_min_score}")


@dataclass(frozen=True)
class TrainConfig:
    """Train an offline RL agent (optionally with the RAORL relaxed state adversary)."""

    __pydantic_config__ = RULES

    dataset: str = DEFAULT_DATASET
    """Dataset id or path: raorl/<task>/<level>-v0, a Minari id, a D4RL name or .hdf5 file."""
    task: tyro.conf.OmitArgPrefixes[TaskFlags] = TaskFlags()
    """The task of one's own data (--env-id, --ref-min-score, --ref-max-score)."""
    algo: Algorithm = "rebrac"
    """Base algorithm."""
    adversary: Annotated[Maybe[bool], left_out("on, except for rorl")] = None
    """Use the relaxed state adversary (RAORL); --no-adversary trains the base algorithm. rorl, a robust method
    of its own, is compared with RAORL as it is: --adversary puts the adversary on it too."""
    alpha: Annotated[Maybe[UnitInterval], left_out("the dataset's value in configs/adversary/")] = None
    """Relaxation weight of the clean target (paper Eq. 7)."""
    eps: Annotated[Maybe[UnitInterval], left_out("the dataset's value in configs/adversary/")] = None
    """Adversary radius per state dimension, as a fraction of --eps-unit."""
    eps_unit: Annotated[Maybe[RadiusUnit], left_out("state_change, the paper's unit")] = None
    """What --eps is a fraction of, per state dimension: state_change = the dataset's mean |s'-s| (the paper's
    unit), state_std = the dataset's state std (the unit raorl robustness attacks in)."""
    steps: AtLeastOne = 15_000
    """Gradient updates per seed (the paper uses 1_000_000; the default is the quick start)."""
    seeds: AtLeastOne = 1
    """Number of seeds trained together in one vmapped process."""
    seed: int = 0
    """First seed; seed k of the run uses seed + k."""
    batch_size: Annotated[Maybe[AtLeastOne], left_out("from configs/: ReBRAC 1024, or 256 under cpu-60k; TD3+BC "
                                                      "and IQL 256")] = None
    """Minibatch size."""
    eval_every: AtLeastOne = 5_000
    """Updates between evaluations (and checkpoints)."""
    eval_episodes: AtLeastOne = 10
    """Episodes per evaluation (deterministic policy)."""
    out: Annotated[Maybe[Path], left_out("runs/<dataset>-<algo>[-raorl]-<time>")] = None
    """Run directory."""
    resume: bool = False
    """Continue the run in --out from its last checkpoint."""
    set: Annotated[tuple[str, ...], left_out("none")] = ()
    """Further algorithm overrides as key=value (e.g. actor_bc=0.01 pgd_steps=5)."""
    weights_dtype: WeightsDtype = "float16"
    """Precision of the committed agent files; every evaluation scores the weights as stored."""
    save_critic: bool = True
    """Commit the critic beside the actor (the min-Q attack needs it; it is twice the actor's size)."""
    profile: Profile = "auto"
    """Hyperparameter set of configs/: d4rl-1m (CORL's, tuned on D4RL at 1M x 1024), cpu-60k (tuned for
    60k x 256 on the locally built datasets); auto: cpu-60k for raorl/* datasets at <= 200k updates,
    d4rl-1m otherwise (D4RL and Minari files, the paper's 1M budget); rorl-attack (rorl only): RORL's settings for
    its adversarial experiments, where it published them (medium datasets), its benchmark settings elsewhere."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.adversary is None:
            # resolved once here, so config.json, sweeps and reports always see a bool
            object.__setattr__(self, "adversary", self.algo != "rorl")
