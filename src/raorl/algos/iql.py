"""Implicit Q-Learning (Kostrikov et al. 2022) with the RAORL relaxed target, following CORL's order.

One update: V regresses on min_i Q'_i(s, a) with the expectile loss (Eq. 5); the critics regress on
r + gamma (1 - d) V(s') (Eq. 6), V being the value network before this update; the actor maximises
the advantage-weighted log-likelihood of the dataset action (Eq. 7) with A = min_i Q'_i(s, a) - V(s);
the target critics move by Polyak averaging every update. The policy is CORL's Gaussian with a
tanh-squashed mean and a state-independent std, so its deterministic action is tanh(mean).

RAORL pushes V(s') down: the critic target becomes r + gamma (1 - d) relax(V(s'), V(adv(s')), alpha).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Annotated, Any

import jax
import jax.numpy as jnp
import optax
from annotated_types import Interval
from flax import struct
from jax.scipy.stats import norm

from raorl import adversary, losses
from raorl.algos.common import AlgoConfig, network_obs, observation_fields
from raorl.networks import CriticEnsemble, TanhGaussianActor, ValueNet
from raorl.validation import NonNegative, Positive

if TYPE_CHECKING:
    from raorl.data import Batch


SCHEDULE_USES_TOTAL_STEPS = True
"""The actor's cosine learning-rate schedule runs over total_steps: a run resumed with more steps is not the
longer run continued (raorl.train refuses to extend it)."""


@dataclass(frozen=True)
class Config(AlgoConfig):
    """IQL with the IQL paper's / CORL's hyperparameters; per-dataset values in configs/iql/.

    The actor's learning rate is cosine-decayed to 0 over total_steps; the target critics move every update.
    """

    value_lr: Positive = 3e-4
    """Adam learning rate of the value network."""
    expectile: Annotated[float, Interval(gt=0, lt=1)] = 0.7
    """Expectile of the value regression (Eq. 5); 0.5 is the mean, larger values approach the max."""
    temperature: NonNegative = 3.0
    """Inverse temperature beta of the advantage weights exp(beta * A) (Eq. 7)."""


class State(struct.PyTreeNode):
    """Everything an IQL update changes, plus the observation statistics it needs."""

    actor: Any
    critic: Any
    critic_target: Any
    value: Any
    actor_opt: Any
    critic_opt: Any
    value_opt: Any
    step: jax.Array
    """Updates done so far."""
    key: jax.Array
    obs_mean: jax.Array
    obs_std: jax.Array
    adv_eps: jax.Array
    """Adversary radius per state dimension in network units, fixed at init from cfg.adversary (eps_scale x radius_unit)."""
    adv_low: jax.Array
    adv_high: jax.Array
    """Dataset observation range in network units (infinite unless given; used by clip_to_data)."""
    act_dim: int = struct.field(pytree_node=False)
    actor_tx: optax.GradientTransformation = struct.field(pytree_node=False)
    critic_tx: optax.GradientTransformation = struct.field(pytree_node=False)
    value_tx: optax.GradientTransformation = struct.field(pytree_node=False)
    """The optimisers of :func:`optimisers` (static: not in checkpoints, which hold their moments)."""


def networks(act_dim: int, cfg: Config) -> tuple[TanhGaussianActor, CriticEnsemble, ValueNet]:
    return (
        TanhGaussianActor(act_dim, cfg.hidden_dims, state_dependent_std=False),
        CriticEnsemble(cfg.hidden_dims, layer_norm=False, num_critics=cfg.num_critics),
        ValueNet(cfg.hidden_dims),
    )


@cache
def optimisers(cfg: Config) -> tuple[optax.GradientTransformation, ...]:
    """Actor (cosine-decayed, as CORL's CosineAnnealingLR), critic and value optimisers, built once per
    config: states of equal configs share them (one jit trace)."""
    actor_lr = optax.cosine_decay_schedule(cfg.actor_lr, cfg.total_steps)
    return optax.adam(actor_lr), optax.adam(cfg.critic_lr), optax.adam(cfg.value_lr)


def init(
    key: jax.Array,
    obs_dim: int,
    act_dim: int,
    cfg: Config,
    obs_mean: Any,
    obs_std: Any,
    radius: Any,
    obs_bounds: tuple[Any, Any] | None = None,
) -> State:
    """Fresh networks (target critics equal to the critics) and optimiser states; ``radius`` is the raw
    per-dimension scale of the adversary's radius (raorl.adversary.radius_scale)."""
    actor, critic, value = networks(act_dim, cfg)
    actor_tx, critic_tx, value_tx = optimisers(cfg)
    k_actor, k_critic, k_value, key = jax.random.split(key, 4)
    obs, act = jnp.zeros((1, obs_dim)), jnp.zeros((1, act_dim))
    actor_params = actor.init(k_actor, obs)
    critic_params = critic.init(k_critic, obs, act)
    value_params = value.init(k_value, obs)
    return State(
        actor=actor_params,
        critic=critic_params,
        critic_target=critic_params,
        value=value_params,
        actor_opt=actor_tx.init(actor_params),
        critic_opt=critic_tx.init(critic_params),
        value_opt=value_tx.init(value_params),
        step=jnp.zeros((), jnp.int32),
        key=key,
        **observation_fields(cfg.adversary, cfg.normalize_states, obs_mean, obs_std, radius, obs_bounds),
        act_dim=act_dim,
        actor_tx=actor_tx,
        critic_tx=critic_tx,
        value_tx=value_tx,
    )


def update(state: State, batch: Batch, cfg: Config) -> tuple[State, dict[str, jax.Array]]:
    """One IQL update (value, critics, actor, target critics), Eqs. 5-7 with the relaxed target."""
    actor, critic, value = networks(state.act_dim, cfg)
    adv_cfg = cfg.adversary
    key, k_adv = jax.random.split(state.key)

    def value_fn(s: jax.Array) -> tuple[jax.Array, None]:
        return value.apply(state.value, s), None

    if adv_cfg.enabled:
        bounds = (state.adv_low, state.adv_high)
        adv_obs, v_clean, _ = adversary.perturb_and_value(k_adv, batch.next_observations, value_fn, state.adv_eps, adv_cfg, bounds)
        next_v = adversary.relax(v_clean, value.apply(state.value, adv_obs), adv_cfg.alpha)
    else:
        v_clean = next_v = value_fn(batch.next_observations)[0]

    q_target = critic.apply(state.critic_target, batch.observations, batch.actions).min(0)

    def value_loss(params: Any) -> tuple[jax.Array, jax.Array]:
        v = value.apply(params, batch.observations)
        return losses.expectile_loss(q_target - v, cfg.expectile), v

    (v_loss, v), v_grads = jax.value_and_grad(value_loss, has_aux=True)(state.value)
    v_updates, value_opt = state.value_tx.update(v_grads, state.value_opt, state.value)
    advantage = q_target - v

    target = batch.rewards + cfg.gamma * (1.0 - batch.dones) * next_v

    def critic_loss(params: Any) -> tuple[jax.Array, jax.Array]:
        q = critic.apply(params, batch.observations, batch.actions)
        return losses.ensemble_mse(q, target).mean(), q

    (c_loss, q), c_grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critic)
    c_updates, critic_opt = state.critic_tx.update(c_grads, state.critic_opt, state.critic)
    critic_params = optax.apply_updates(state.critic, c_updates)

    weights = losses.awr_weights(advantage, cfg.temperature)

    def actor_loss(params: Any) -> jax.Array:
        mean, log_std = actor.apply(params, batch.observations)
        log_prob = norm.logpdf(batch.actions, jnp.tanh(mean), jnp.exp(log_std)).sum(-1)
        return losses.awr_actor_loss(weights, log_prob)

    a_loss, a_grads = jax.value_and_grad(actor_loss)(state.actor)
    a_updates, actor_opt = state.actor_tx.update(a_grads, state.actor_opt, state.actor)

    new_state = state.replace(
        actor=optax.apply_updates(state.actor, a_updates),
        critic=critic_params,
        critic_target=optax.incremental_update(critic_params, state.critic_target, cfg.tau),
        value=optax.apply_updates(state.value, v_updates),
        actor_opt=actor_opt,
        critic_opt=critic_opt,
        value_opt=value_opt,
        step=state.step + 1,
        key=key,
    )
    metrics = {
        "value_loss": v_loss,
        "critic_loss": c_loss,
        "actor_loss": a_loss,
        "q_mean": q.min(0).mean(),
        "v_mean": v.mean(),
        "target_mean": target.mean(),
        "advantage_mean": advantage.mean(),
        "weight_mean": weights.mean(),
        "adv_value_drop": (v_clean - next_v).mean(),
    }
    return new_state, metrics


def act(state: State, raw_obs: jax.Array, cfg: Config) -> jax.Array:
    """Deterministic action tanh(mean) for raw observations (CORL's IQL evaluation)."""
    actor, _, _ = networks(state.act_dim, cfg)
    mean, _ = actor.apply(state.actor, network_obs(raw_obs, state.obs_mean, state.obs_std))
    return jnp.tanh(mean)


def q_value(state: State, raw_obs: jax.Array, action: jax.Array, cfg: Config) -> jax.Array:
    """min_i Q_i(s, a) of the online critics for raw observations, shape (B,)."""
    _, critic, _ = networks(state.act_dim, cfg)
    return critic.apply(state.critic, network_obs(raw_obs, state.obs_mean, state.obs_std), action).min(0)


def actor_params(state: State) -> Any:
    """The actor's flax variables (what export saves; its log_std is not needed for tanh(mean))."""
    return state.actor
