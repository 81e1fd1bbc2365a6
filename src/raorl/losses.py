"""Small pure loss functions shared by the algorithms (rlax style: no state, shapes checked).

Every function checks the ranks and shapes of its inputs at trace time, so a transposed or
unsqueezed array fails loudly instead of broadcasting into a silently wrong loss. Target networks
and optimiser updates live in :mod:`raorl.algos`; Polyak averaging is ``optax.incremental_update``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

EXP_ADV_MAX = 100.0
"""Upper clip of IQL's advantage weights exp(temperature * A) (IQL reference code, CORL)."""


def _check(x: jax.Array, ndim: int, name: str) -> None:
    if x.ndim != ndim:
        raise ValueError(f"{name}: expected an array of rank {ndim}, got shape {x.shape}")


def _check_same(x: jax.Array, y: jax.Array, names: str) -> None:
    if x.shape != y.shape:
        raise ValueError(f"{names}: shapes differ, {x.shape} vs {y.shape}")


def ensemble_mse(q: jax.Array, target: jax.Array) -> jax.Array:
    """Per-critic TD loss mean_b (Q_i(s_b, a_b) - y_b)^2, shape (num_critics,).

    TD3 (Fujimoto et al. 2018, Eq. 10) and ReBRAC sum it over the critics; IQL averages it.
    ``q`` is (num_critics, B), ``target`` is (B,) and is not differentiated.
    """
    _check(q, 2, "q")
    _check(target, 1, "target")
    if q.shape[1] != target.shape[0]:
        raise ValueError(f"q, target: batch sizes of the shapes differ, {q.shape} vs {target.shape}")
    return jnp.mean((q - jax.lax.stop_gradient(target)[None]) ** 2, axis=1)


def bc_penalty(actions: jax.Array, data_actions: jax.Array) -> jax.Array:
    """Squared distance ||a - a_data||^2 summed over action dimensions, shape (B,) (ReBRAC, Eqs. 3-4)."""
    _check(actions, 2, "actions")
    _check_same(actions, data_actions, "actions, data_actions")
    return jnp.sum((actions - data_actions) ** 2, axis=-1)


def rebrac_actor_loss(q: jax.Array, actions: jax.Array, data_actions: jax.Array, actor_bc: float) -> jax.Array:
    """ReBRAC's actor loss mean_b(actor_bc * ||pi(s) - a||^2 - lambda * Q(s, pi(s))) (Tarasov et al. 2023, Eq. 3).

    lambda = 1 / mean_b |Q| is held constant (stop-gradient), as in CORL's ``normalize_q``; ``q`` is
    the minimum over the critic ensemble, shape (B,).
    """
    _check(q, 1, "q")
    penalty = bc_penalty(actions, data_actions)
    lmbda = jax.lax.stop_gradient(1.0 / jnp.abs(q).mean())
    return jnp.mean(actor_bc * penalty - lmbda * q)


def td3bc_actor_loss(q: jax.Array, actions: jax.Array, data_actions: jax.Array, alpha: float) -> jax.Array:
    """TD3+BC's actor loss -lambda * mean_b Q(s, pi(s)) + mean_{b,j} (pi(s) - a)^2 (Fujimoto & Gu 2021, Eq. 3).

    lambda = alpha / mean_b |Q| is held constant; ``q`` is the first critic's value, shape (B,). The
    behaviour-cloning term averages over batch *and* action dimensions (the reference code's
    ``F.mse_loss``), unlike ReBRAC's per-sample sum.
    """
    _check(q, 1, "q")
    _check(actions, 2, "actions")
    _check_same(actions, data_actions, "actions, data_actions")
    lmbda = jax.lax.stop_gradient(alpha / jnp.abs(q).mean())
    return -lmbda * q.mean() + jnp.mean((actions - data_actions) ** 2)


def expectile_loss(diff: jax.Array, expectile: float) -> jax.Array:
    """IQL's asymmetric L2 loss mean_b |tau - 1(u < 0)| u^2 with u = Q(s, a) - V(s) (Kostrikov et al. 2022, Eq. 5)."""
    _check(diff, 1, "diff")
    weight = jnp.where(diff < 0, 1.0 - expectile, expectile)
    return jnp.mean(weight * diff**2)


def awr_weights(advantage: jax.Array, temperature: float, max_weight: float = EXP_ADV_MAX) -> jax.Array:
    """Advantage weights min(exp(temperature * A), max_weight), not differentiated (IQL, Eq. 7)."""
    _check(advantage, 1, "advantage")
    return jnp.minimum(jnp.exp(temperature * jax.lax.stop_gradient(advantage)), max_weight)


def awr_actor_loss(weights: jax.Array, log_prob: jax.Array) -> jax.Array:
    """Advantage-weighted regression -mean_b w_b log pi(a_b | s_b) (IQL, Eq. 7)."""
    _check(weights, 1, "weights")
    _check_same(weights, log_prob, "weights, log_prob")
    return -jnp.mean(jax.lax.stop_gradient(weights) * log_prob)


def target_policy_noise(key: jax.Array, shape: tuple[int, ...], std: float, clip: float) -> jax.Array:
    """TD3's target policy smoothing noise clip(N(0, std^2), -clip, clip) (Fujimoto et al. 2018, Eq. 15).

    Sampled once per update and added to the target actor's output; the caller clips the sum to
    the action bounds. Kept separate from the addition so the adversary can reuse the same noise.
    """
    return jnp.clip(std * jax.random.normal(key, shape), -clip, clip)
