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


def sac_actor_loss(log_prob: jax.Array, q: jax.Array, alpha: jax.Array | float) -> jax.Array:
    """SAC's policy loss mean_b(alpha * log pi(a~_b | s_b) - Q(s_b, a~_b)), a~ ~ pi reparameterised
    (Haarnoja et al. 2018, Eq. 7 as written in Eq. 18 of the applications paper); SAC-N takes Q = min over the
    ensemble (An et al. 2021). ``alpha`` is the entropy weight before this update (not differentiated)."""
    _check(log_prob, 1, "log_prob")
    _check_same(log_prob, q, "log_prob, q")
    return jnp.mean(jax.lax.stop_gradient(alpha) * log_prob - q)


def sac_alpha_loss(log_alpha: jax.Array, log_prob: jax.Array, target_entropy: float) -> jax.Array:
    """Automatic entropy tuning -mean_b(log alpha * (log pi(a~_b | s_b) + H_target)) (Haarnoja et al. 2018b, Eq. 18,
    on log alpha as rlkit and RORL optimise it); the log-probabilities are not differentiated."""
    _check(log_prob, 1, "log_prob")
    return -jnp.mean(log_alpha * jax.lax.stop_gradient(log_prob + target_entropy))


def gaussian_symmetric_kl(mean_p: jax.Array, log_std_p: jax.Array, mean_q: jax.Array, log_std_q: jax.Array) -> jax.Array:
    """KL(p || q) + KL(q || p) of diagonal Gaussians, summed over the last axis: RORL's policy-smoothing distance
    D_J(pi(.|s), pi(.|s~)) on the pre-tanh Gaussians (Yang et al. 2022, Eq. 4). All inputs (..., act_dim)."""
    for x, name in ((log_std_p, "log_std_p"), (mean_q, "mean_q"), (log_std_q, "log_std_q")):
        _check_same(mean_p, x, f"mean_p, {name}")
    var_p, var_q = jnp.exp(2.0 * log_std_p), jnp.exp(2.0 * log_std_q)
    sq = (mean_p - mean_q) ** 2
    kl_pq = log_std_q - log_std_p + (var_p + sq) / (2.0 * var_q) - 0.5
    kl_qp = log_std_p - log_std_q + (var_q + sq) / (2.0 * var_p) - 0.5
    return jnp.sum(kl_pq + kl_qp, axis=-1)


def max_over_samples(values: jax.Array) -> jax.Array:
    """mean_b max_k values[b, k]: RORL's worst case over the num_samples perturbed copies of each state
    (Yang et al. 2022, Eqs. 3-4: the max over s~ in the ball, estimated from the samples). ``values`` (B, K)."""
    _check(values, 2, "values")
    return jnp.mean(jnp.max(values, axis=1))


def asymmetric_smoothing(diff: jax.Array, tau: float) -> jax.Array:
    """RORL's Q-smoothing penalty per element, (1 - tau) * max(d, 0)^2 + tau * min(d, 0)^2 with
    d = Q(s~, a) - Q(s, a) (Yang et al. 2022, Eq. 3; the weights as RORL's code assigns them: with tau = 0.2 a
    perturbed value above the clean one costs 4x one below it). Same shape as ``diff``."""
    return (1.0 - tau) * jnp.maximum(diff, 0.0) ** 2 + tau * jnp.minimum(diff, 0.0) ** 2


def ood_penalty(q_ood: jax.Array, weight: jax.Array | float) -> jax.Array:
    """RORL's OOD loss mean (Q_i(s~, a~) - y_i)^2 with the pseudo-target y_i = Q_i(s~, a~) - weight * std_j Q_j(s~, a~)
    held fixed (Yang et al. 2022, Eq. 5): each critic is pulled down by ``weight`` ensemble standard deviations
    (unbiased, as torch.std) at perturbed states with the policy's actions. ``q_ood`` is (num_critics, N)."""
    _check(q_ood, 2, "q_ood")
    if q_ood.shape[0] < 2:
        raise ValueError(f"q_ood: the ensemble's std needs at least 2 critics, got shape {q_ood.shape}")
    target = jax.lax.stop_gradient(q_ood - weight * jnp.std(q_ood, axis=0, ddof=1))
    return jnp.mean((target - q_ood) ** 2)


def decayed_weight(step: jax.Array, start: float, minimum: float, decay: float) -> jax.Array:
    """max(start - decay * step, minimum): RORL's OOD weight at update ``step`` (0-based), lowered by ``decay``
    after each update down to ``minimum``."""
    # in the default float type (float64 under jax_enable_x64), so a float64 check reproduces RORL's Python floats
    return jnp.maximum(start - decay * jnp.asarray(step, jnp.result_type(float)), minimum)
