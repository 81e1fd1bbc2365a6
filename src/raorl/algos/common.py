"""Pieces every algorithm's state shares: observation statistics and the adversary's radius and bounds."""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from raorl.adversary import AdversaryConfig, eps_from_stats


def observation_fields(
    adversary: AdversaryConfig,
    normalize_states: bool,
    obs_mean: Any,
    obs_std: Any,
    state_diff: Any,
    obs_bounds: tuple[Any, Any] | None,
) -> dict[str, jax.Array]:
    """obs_mean, obs_std, adv_eps, adv_low, adv_high for a State, all (obs_dim,) in network units.

    ``obs_mean``/``obs_std`` are the transform the train loop applied to the batches (zeros and
    ones when the config does not normalise states); ``act`` and ``q_value`` apply the same one to
    raw observations. ``obs_bounds`` is the dataset's raw (low, high) observation range, needed
    only for ``clip_to_data``; without it the bounds are infinite.
    """
    mean, std = jnp.asarray(obs_mean, jnp.float32), jnp.asarray(obs_std, jnp.float32)
    if mean.ndim != 1 or mean.shape != std.shape or jnp.shape(state_diff) != mean.shape:
        raise ValueError(
            f"obs_mean, obs_std, state_diff: expected equal (obs_dim,) shapes, got "
            f"{mean.shape}, {std.shape}, {jnp.shape(state_diff)}"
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
    eps = eps_from_stats(jnp.asarray(state_diff, jnp.float32), std, adversary.eps_scale, normalize_states)
    return {"obs_mean": mean, "obs_std": std, "adv_eps": eps, "adv_low": low, "adv_high": high}


def network_obs(raw_obs: jax.Array, obs_mean: jax.Array, obs_std: jax.Array) -> jax.Array:
    """Raw observations in network units, (s - mean) / std, as the train loop prepared the batches."""
    return (jnp.asarray(raw_obs, jnp.float32) - obs_mean) / obs_std

