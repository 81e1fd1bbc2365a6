"""What every algorithm shares: the common config fields, observation statistics and the adversary's radius and bounds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import jax
import jax.numpy as jnp
from annotated_types import Interval

from raorl.adversary import AdversaryConfig, eps_from_stats
from raorl.validation import RULES, AtLeastOne, NonEmpty, Positive, UnitInterval, check_fields

@dataclass(frozen=True)
class AlgoConfig:
    """Fields of every base algorithm's config (defaults: TD3+BC's and IQL's, CORL); each algorithm adds its own."""

    __pydantic_config__ = RULES

    adversary: AdversaryConfig = AdversaryConfig()
    """The relaxed state adversary (RAORL); adversary.enabled=False is the base algorithm."""
    hidden_dims: Annotated[tuple[AtLeastOne, ...], NonEmpty] = (256, 256)
    """Hidden layer widths of the actor and of every critic (and of IQL's value network)."""
    actor_lr: Positive = 3e-4
    """Adam learning rate of the actor (IQL: the initial rate of its cosine schedule)."""
    critic_lr: Positive = 3e-4
    """Adam learning rate of the critics."""
    batch_size: AtLeastOne = 256
    """Minibatch size (used by the train loop)."""
    gamma: UnitInterval = 0.99
    """Discount factor."""
    tau: Annotated[float, Interval(gt=0, le=1)] = 5e-3
    """Polyak rate of the target networks (TD3 family: on actor updates; IQL: every update)."""
    num_critics: AtLeastOne = 2
    """Size of the critic ensemble (targets and advantages use the minimum over it)."""
    normalize_states: bool = True
    """The train loop normalises states with the dataset's mean and std."""
    normalize_reward: bool = False
    """Divide rewards by (max - min episode return) / 1000 before reward_scale and reward_bias."""
    reward_scale: float = 1.0
    """Rewards become r * reward_scale + reward_bias (after the optional normalisation)."""
    reward_bias: float = 0.0
    """Added to every reward after reward_scale (AntMaze: -1)."""
    total_steps: AtLeastOne = 1_000_000
    """Length of the run in updates, set by the train loop (only IQL's actor schedule uses it)."""

    def __post_init__(self) -> None:
        check_fields(self)


def observation_fields(
    adversary: AdversaryConfig,
    normalize_states: bool,
    obs_mean: Any,
    obs_std: Any,
    radius: Any,
    obs_bounds: tuple[Any, Any] | None,
) -> dict[str, jax.Array]:
    """obs_mean, obs_std, adv_eps, adv_low, adv_high for a State, all (obs_dim,) in network units.

    ``obs_mean``/``obs_std`` are the transform the train loop applied to the batches (zeros and
    ones when the config does not normalise states); ``act`` and ``q_value`` apply the same one to
    raw observations. ``radius`` is the raw per-dimension scale of the adversary's radius
    (:func:`raorl.adversary.radius_scale` for ``adversary.radius_unit``). ``obs_bounds`` is the dataset's raw (low, high) observation range, needed
    only for ``clip_to_data``; without it the bounds are infinite.
    """
    mean, std = jnp.asarray(obs_mean, jnp.float32), jnp.asarray(obs_std, jnp.float32)
    if mean.ndim != 1 or mean.shape != std.shape or jnp.shape(radius) != mean.shape:
        raise ValueError(
            f"obs_mean, obs_std, radius: expected equal (obs_dim,) shapes, got "
            f"{mean.shape}, {std.shape}, {jnp.shape(radius)}"
        )
    if obs_bounds is None:
        if adversary.enabled and adversary.clip_to_data:
            raise ValueError("adversary.clip_to_data=True: init needs obs_bounds=(low, high) of the dataset")
        low, high = jnp.full_like(mean, -jnp.inf), jnp.full_like(mean, jnp.inf)
    else:
        low, high = (jnp.asarray(b, jnp.float32) for b in obs_bounds)
        if low.shape != mean.shape or high.shape != mean.shape:
            raise ValueError(f"obs_bounds: expected two arrays of shape {mean.shape}, got {low.shape}, {high.shape}")
        low, high = (low - mean) / std, (high - mean) / std
    eps = eps_from_stats(jnp.asarray(radius, jnp.float32), std, adversary.eps_scale, normalize_states)
    return {"obs_mean": mean, "obs_std": std, "adv_eps": eps, "adv_low": low, "adv_high": high}


def network_obs(raw_obs: jax.Array, obs_mean: jax.Array, obs_std: jax.Array) -> jax.Array:
    """Raw observations in network units, (s - mean) / std, as the train loop prepared the batches."""
    return (jnp.asarray(raw_obs, jnp.float32) - obs_mean) / obs_std

