"""RORL (Yang et al. 2022, "RORL: Robust Offline Reinforcement Learning via Conservative Smoothing") on SAC-N.

RORL adds three terms to SAC-N's update (:mod:`raorl.algos.sac_n`), each on states perturbed uniformly in an
L_inf ball of eps x the state std per dimension (``num_samples`` offsets drawn per term and update, shared by every
state of the batch, as RORL's ``_get_noised_obs`` draws them; with normalised states the ball is eps wide in
network units):

* policy smoothing (Eq. 4): policy_smooth_reg x mean_b max_k D_J(pi(.|s_b), pi(.|s_b + delta_k)), D_J the symmetric
  KL of the pre-tanh Gaussians, added to the actor's loss;
* Q smoothing (Eq. 3): q_smooth_reg x mean_b max_k mean_i rho_tau(Q_i(s_b + delta_k, a_b) - Q_i(s, a)), the
  asymmetric square of :func:`raorl.losses.asymmetric_smoothing`, added to the critics' loss;
* OOD penalty (Eq. 5): q_ood_reg x :func:`raorl.losses.ood_penalty` at s + delta with actions sampled from the
  policy, its weight decaying from q_ood_uncertainty_reg by q_ood_uncertainty_decay per update to
  q_ood_uncertainty_reg_min.

A term whose eps or weight is 0 is not computed (as RORL skips it), so RORL with all three off is SAC-N bit for
bit. Per-dataset values are RORL's published ones (configs/rorl/, its scripts/get_config.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import jax
import jax.numpy as jnp

from raorl import losses
from raorl.algos import sac_n
from raorl.algos.sac_n import SCHEDULE_USES_TOTAL_STEPS, State, act, actor_params, init, networks, q_value
from raorl.networks import tanh_gaussian_sample
from raorl.validation import AtLeastOne, NonNegative, UnitInterval

if TYPE_CHECKING:
    from raorl.data import Batch

__all__ = ["SCHEDULE_USES_TOTAL_STEPS", "Config", "State", "act", "actor_params", "init", "q_value", "update"]


@dataclass(frozen=True)
class Config(sac_n.Config):
    """RORL on SAC-N; the defaults are RORL's hopper benchmark values, per-dataset ones in configs/rorl/."""

    num_samples: AtLeastOne = 20
    """Perturbed copies of each state per term and update (the max in Eqs. 3-4 is taken over them)."""
    policy_smooth_eps: NonNegative = 0.005
    """Radius of the policy-smoothing perturbations, in state std per dimension."""
    policy_smooth_reg: NonNegative = 0.1
    """Weight of the policy-smoothing term in the actor's loss."""
    q_smooth_eps: NonNegative = 0.005
    """Radius of the Q-smoothing perturbations, in state std per dimension."""
    q_smooth_reg: NonNegative = 1e-4
    """Weight of the Q-smoothing term in the critics' loss."""
    q_smooth_tau: UnitInterval = 0.2
    """tau of the asymmetric square: a perturbed value above the clean one is weighted 1 - tau, one below it tau."""
    q_smooth_pairing: Literal["tiled", "same_state"] = "tiled"
    """Which clean value each perturbed one is compared with in Q smoothing. tiled: as RORL's code does it (its
    ``qs_pred.repeat(1, num_samples, 1)`` tiles the batch, so perturbed copy k of state b meets the clean value of
    state (b * num_samples + k) mod B), the code behind RORL's published numbers; same_state: Q(s_b, a_b), as
    Eq. 3 of the RORL paper writes it."""
    q_ood_eps: NonNegative = 0.01
    """Radius of the OOD perturbations, in state std per dimension (0: at the dataset's states, as PBRL)."""
    q_ood_reg: NonNegative = 0.5
    """Weight of the OOD term in the critics' loss."""
    q_ood_uncertainty_reg: NonNegative = 3.0
    """Initial number of ensemble stds the OOD pseudo-target lies below each critic."""
    q_ood_uncertainty_reg_min: NonNegative = 1.0
    """Floor of that number."""
    q_ood_uncertainty_decay: NonNegative = 1e-6
    """Decrease of that number per update."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.q_ood_uncertainty_reg_min > self.q_ood_uncertainty_reg:
            raise ValueError(f"q_ood_uncertainty_reg_min={self.q_ood_uncertainty_reg_min}: must not exceed "
                             f"q_ood_uncertainty_reg={self.q_ood_uncertainty_reg}")
        if self.q_ood_reg > 0 and self.q_ood_uncertainty_reg > 0 and self.num_critics < 2:
            raise ValueError(f"num_critics={self.num_critics}: RORL's OOD term needs the std of at least 2 critics")


def ball_offsets(key: jax.Array, num_samples: int, obs_dim: int, eps: float) -> jax.Array:
    """num_samples offsets U(-eps, eps)^obs_dim, shape (num_samples, obs_dim), shared by every state (RORL)."""
    return 2.0 * eps * (jax.random.uniform(key, (num_samples, obs_dim)) - 0.5)


def perturbed(obs: jax.Array, offsets: jax.Array) -> jax.Array:
    """Every state with every offset, (B * K, obs_dim) ordered state-major: row b * K + k is s_b + delta_k."""
    return (obs[:, None, :] + offsets[None]).reshape(-1, obs.shape[-1])


def paired_clean(q: jax.Array, num_samples: int, pairing: str) -> jax.Array:
    """The clean values (num_critics, B * K) each perturbed value Q_i(s_b + delta_k, a_b) (row b * K + k) is compared
    with in Q smoothing: Q_i(s_b, a_b) for ``same_state``; for ``tiled`` the value at row (b * K + k) mod B, as
    RORL's ``qs_pred.repeat(1, num_samples, 1)`` lines them up (``q`` is (num_critics, B))."""
    if pairing == "tiled":
        return jnp.tile(q, (1, num_samples))
    if pairing == "same_state":
        return jnp.repeat(q, num_samples, axis=1)
    raise ValueError(f"q_smooth_pairing={pairing!r}: choose tiled or same_state")


def update(state: State, batch: Batch, cfg: Config) -> tuple[State, dict[str, jax.Array]]:
    """One RORL update: SAC-N's with RORL's three terms (Yang et al. 2022, Eqs. 3-5; module doc)."""
    actor, critic = networks(state.act_dim, cfg)
    obs, k = batch.observations, cfg.num_samples
    b, obs_dim = obs.shape

    def actor_term(params: Any, dist: tuple[jax.Array, jax.Array], key: jax.Array) -> sac_n.Extra:
        if not (cfg.policy_smooth_eps > 0 and cfg.policy_smooth_reg > 0):
            return jnp.zeros(()), {}
        mean, log_std = (jnp.repeat(x, k, axis=0) for x in dist)
        noised_mean, noised_log_std = actor.apply(params, perturbed(obs, ball_offsets(key, k, obs_dim, cfg.policy_smooth_eps)))
        kl = losses.gaussian_symmetric_kl(mean, log_std, noised_mean, noised_log_std).reshape(b, k)
        loss = cfg.policy_smooth_reg * losses.max_over_samples(kl)
        return loss, {"policy_smooth_loss": loss}

    def critic_term(params: Any, q: jax.Array, key: jax.Array) -> sac_n.Extra:
        k_smooth, k_ood, k_ood_action = jax.random.split(key, 3)
        total, metrics = jnp.zeros(()), {}
        if cfg.q_smooth_eps > 0 and cfg.q_smooth_reg > 0:
            noised = perturbed(obs, ball_offsets(k_smooth, k, obs_dim, cfg.q_smooth_eps))
            q_noised = critic.apply(params, noised, jnp.repeat(batch.actions, k, axis=0))
            diff = q_noised - paired_clean(q, k, cfg.q_smooth_pairing)
            per_sample = losses.asymmetric_smoothing(diff, cfg.q_smooth_tau).mean(0).reshape(b, k)
            smooth = cfg.q_smooth_reg * losses.max_over_samples(per_sample)
            total, metrics = total + smooth, {**metrics, "q_smooth_loss": smooth}
        if cfg.q_ood_reg > 0:
            weight = losses.decayed_weight(state.step, cfg.q_ood_uncertainty_reg, cfg.q_ood_uncertainty_reg_min,
                                           cfg.q_ood_uncertainty_decay)
            if cfg.q_ood_uncertainty_reg > 0:
                noised = perturbed(obs, ball_offsets(k_ood, k, obs_dim, cfg.q_ood_eps))
                ood_actions, _ = tanh_gaussian_sample(k_ood_action, *actor.apply(state.actor, noised))
                q_ood = critic.apply(params, noised, jax.lax.stop_gradient(ood_actions))
                ood = cfg.q_ood_reg * losses.ood_penalty(q_ood, weight)
                total = total + ood
                metrics = {**metrics, "q_ood_loss": ood, "q_ood_std": jnp.std(q_ood, axis=0, ddof=1).mean()}
            metrics = {**metrics, "q_ood_uncertainty_reg": weight}
        return total, metrics

    return sac_n.sac_update(state, batch, cfg, actor_term, critic_term)
