"""ReBRAC (Tarasov et al. 2023), the paper's base algorithm, with the RAORL relaxed target.

ReBRAC is TD3+BC with deeper networks, LayerNorm in the critics, large batches, a decoupled
actor penalty and a penalty on the next action inside the critic target (Eqs. 3-4):

    actor:  mean_b(actor_bc * ||pi(s) - a||^2 - Q(s, pi(s)) / mean|Q|),  Q = min over critics
    target: r + gamma (1 - d) (min_i Q'_i(s', a~') - critic_bc * ||a~' - a'||^2)

It shares State, init, act and q_value with :mod:`raorl.algos.td3bc`; only the losses differ.
Per-dataset actor_bc / critic_bc are CORL's published values (configs/rebrac/).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated

import jax

from raorl import losses
from raorl.algos.td3bc import SCHEDULE_USES_TOTAL_STEPS, State, TD3Base, act, actor_params, init, q_value, td3_update
from raorl.validation import AtLeastOne, NonEmpty, NonNegative, Positive

if TYPE_CHECKING:
    from raorl.data import Batch

__all__ = ["SCHEDULE_USES_TOTAL_STEPS", "Config", "State", "act", "actor_params", "init", "q_value", "update"]


@dataclass(frozen=True)
class Config(TD3Base):
    """ReBRAC with CORL's MuJoCo hyperparameters; per-dataset values in configs/rebrac/."""

    hidden_dims: Annotated[tuple[AtLeastOne, ...], NonEmpty] = (256, 256, 256)
    """Hidden layer widths of the actor and of every critic (ReBRAC: 3 x 256)."""
    actor_lr: Positive = 1e-3
    """Adam learning rate of the actor."""
    critic_lr: Positive = 1e-3
    """Adam learning rate of the critics."""
    batch_size: AtLeastOne = 1024
    """Minibatch size (used by the train loop)."""
    critic_layer_norm: bool = True
    """LayerNorm after every hidden layer of the critics (ReBRAC: on)."""
    hidden_bias_init: float | None = 0.1
    """Constant init of hidden-layer biases (CORL's ReBRAC, after EDAC: 0.1)."""
    normalize_states: bool = False
    """The train loop normalises states with the dataset's mean and std (CORL's ReBRAC: off)."""
    actor_bc: NonNegative = 0.01
    """beta_1: weight of ||pi(s) - a||^2 in the actor loss (Eq. 3)."""
    critic_bc: NonNegative = 0.01
    """beta_2: weight of ||a~' - a'||^2 subtracted from the next-state value in the target (Eq. 4)."""


def update(state: State, batch: Batch, cfg: Config, actor_step: bool | None = None) -> tuple[State, dict[str, jax.Array]]:
    """One ReBRAC update (critics every step, actor and targets every policy_freq steps)."""

    def objective(q: jax.Array, pi: jax.Array, data_actions: jax.Array) -> jax.Array:
        return losses.rebrac_actor_loss(q.min(0), pi, data_actions, cfg.actor_bc)

    return td3_update(state, batch, cfg, objective, critic_bc=cfg.critic_bc, actor_step=actor_step)
