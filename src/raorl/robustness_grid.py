"""What one robustness sweep varies: an observation attack over radii, or one simulator parameter over ratios.

One declaration shared by ``raorl robustness`` (its command-line options) and the sweep YAML's
``robustness:`` entries, so the two cannot drift apart. It lives apart from :mod:`raorl.robustness`
because that module imports Gymnasium, MuJoCo and matplotlib, which :mod:`raorl.sweep` does not need
to validate a YAML.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal, get_args

from raorl.commands.flags import Maybe, left_out
from raorl.validation import RULES, AtLeastOne, NonEmpty, NonNegative, Positive, check_fields

Attack = Literal["random", "min_q", "action_diff"]
Dynamics = Literal["mass", "friction", "gravity", "mass_friction"]
AttackOrder = Literal["first", "zero"]
ATTACKS: tuple[str, ...] = get_args(Attack)
DYNAMICS: tuple[str, ...] = get_args(Dynamics)
DEFAULT_EPS: tuple[float, ...] = (0.0, 0.025, 0.05, 0.075, 0.1)
"""Attack radii of the paper's Table 2 (right), in units of the dataset's per-dimension state std."""
DEFAULT_ATTACK_STEPS = 10
"""Projected signed-gradient steps of a first-order attack unless a sweep says otherwise."""
DEFAULT_RATIOS: tuple[float, ...] = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5)
"""Scale factors of the changed dynamics (the paper's Figure 2 spans 0.5-1.5)."""


@dataclass(frozen=True, kw_only=True)
class RobustnessGrid:
    """One sweep of raorl.robustness.evaluate_robustness: give exactly one of `attack` or `dynamics`."""

    __pydantic_config__ = RULES

    attack: Annotated[Maybe[Attack], left_out("none: give --attack or --dynamics")] = None
    """Observation attack (an L-inf ball of eps x the dataset's state std), swept over `eps`."""
    eps: Annotated[tuple[NonNegative, ...], NonEmpty] = DEFAULT_EPS
    """Attack radii (the paper's Table 2 right)."""
    attack_steps: AtLeastOne = DEFAULT_ATTACK_STEPS
    """Signed-gradient steps of a first-order attack."""
    attack_order: AttackOrder = "first"
    """first: projected gradient steps; zero: best of 50 random samples (RORL)."""
    dynamics: Annotated[Maybe[Dynamics], left_out("none: give --attack or --dynamics")] = None
    """Scale body masses, friction coefficients or gravity, swept over `ratios`."""
    ratios: Annotated[tuple[Positive, ...], NonEmpty] = DEFAULT_RATIOS
    """Scale factors of the changed dynamics."""
    episodes: AtLeastOne = 10
    """Episodes per point and seed."""
    seed: int = 0
    """Seed of the first evaluation episode."""
    max_episode_steps: Annotated[Maybe[AtLeastOne], left_out("the task's own time limit")] = None
    """Episode length cap (YAML: null for the task's own)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if (self.attack is None) == (self.dynamics is None):
            raise ValueError("give exactly one of attack or dynamics")
        # a repeated value would be evaluated, stored and averaged twice
        for name in ("eps", "ratios"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise ValueError(f"{name}: {list(values)} repeats a value")

    def evaluate_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of raorl.robustness.evaluate_robustness for this sweep (the unused grid left out)."""
        if self.attack is not None:
            sweep: dict[str, Any] = {"attack": self.attack, "eps": list(self.eps),
                                     "attack_steps": self.attack_steps, "attack_order": self.attack_order}
        else:
            sweep = {"dynamics": self.dynamics, "ratios": list(self.ratios)}
        return {**sweep, "episodes": self.episodes, "seed": self.seed, "max_episode_steps": self.max_episode_steps}
