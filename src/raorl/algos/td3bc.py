"""TD3+BC (Fujimoto & Gu 2021) and the TD3-family update that ReBRAC reuses, with the RAORL target.

One update (CORL's order): the critics regress on the TD3 target with target policy smoothing,
r + gamma * (1 - d) * min_i Q'_i(s', a~'), a~' = clip(pi'(s') + clip(noise), -1, 1); every
``policy_freq``-th update (update counter % policy_freq == 0, counted from 0) the actor takes one
step on its loss against the freshly updated critics and both target networks move by Polyak
averaging. With the adversary enabled the next-state value is the relaxed mixture of Eq. 7, the
value pushed down being min_i Q'_i(s', a~') with the same smoothing noise as the clean term, whose
forward pass it shares.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import optax
from flax import struct

from raorl import adversary, losses
from raorl.algos.common import AlgoConfig, network_obs, observation_fields
from raorl.networks import CriticEnsemble, DeterministicActor
from raorl.validation import AtLeastOne, NonNegative

if TYPE_CHECKING:
    from raorl.data import Batch

ActorObjective = Callable[[jax.Array, jax.Array, jax.Array], jax.Array]
"""(Q of every critic at (s, pi(s)) (num_critics, B), pi(s), dataset actions) -> scalar actor loss."""


SCHEDULE_USES_TOTAL_STEPS = False
"""No schedule depends on total_steps: a run resumed with more steps equals the longer run from the start."""


@dataclass(frozen=True)
class TD3Base(AlgoConfig):
    """Fields shared by the TD3 family (TD3+BC, ReBRAC); the defaults are TD3+BC's (CORL)."""

    policy_noise: NonNegative = 0.2
    """Std of the target policy smoothing noise."""
    noise_clip: NonNegative = 0.5
    """Clip of the target policy smoothing noise."""
    policy_freq: AtLeastOne = 2
    """One actor and target update every policy_freq critic updates."""
    critic_layer_norm: bool = False
    """LayerNorm after every hidden layer of the critics."""
    hidden_bias_init: float | None = None
    """Constant init of hidden-layer biases; None: PyTorch's fan-in uniform (TD3+BC). ReBRAC: 0.1 (CORL)."""


@dataclass(frozen=True)
class Config(TD3Base):
    """TD3+BC (Fujimoto & Gu 2021) with CORL's hyperparameters; per-dataset values in configs/td3bc/."""

    td3_alpha: NonNegative = 2.5
    """TD3+BC's alpha: the actor maximises (alpha / mean|Q|) * Q - ||pi(s) - a||^2 (Eq. 3)."""


class State(struct.PyTreeNode):
    """Everything a TD3-family update changes, the optimisers that change it, and the observation statistics."""

    actor: Any
    actor_target: Any
    critic: Any
    critic_target: Any
    actor_opt: Any
    critic_opt: Any
    step: jax.Array
    """Updates done so far; the actor moves when step % policy_freq == 0."""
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
    """Adam of the actor and of the critics (static: not in checkpoints, which hold their moments)."""


def networks(act_dim: int, cfg: TD3Base) -> tuple[DeterministicActor, CriticEnsemble]:
    return (DeterministicActor(act_dim, cfg.hidden_dims, bias_const=cfg.hidden_bias_init),
            CriticEnsemble(cfg.hidden_dims, cfg.critic_layer_norm, cfg.num_critics, bias_const=cfg.hidden_bias_init))


@cache
def optimisers(cfg: TD3Base) -> tuple[optax.GradientTransformation, optax.GradientTransformation]:
    """Actor and critic Adam, built once per config: states of equal configs share them (one jit trace)."""
    return optax.adam(cfg.actor_lr), optax.adam(cfg.critic_lr)


def init(
    key: jax.Array,
    obs_dim: int,
    act_dim: int,
    cfg: TD3Base,
    obs_mean: Any,
    obs_std: Any,
    radius: Any,
    obs_bounds: tuple[Any, Any] | None = None,
) -> State:
    """Fresh networks (targets equal to the online networks, as in CORL) and optimiser states; ``radius`` is the raw
    per-dimension scale of the adversary's radius (raorl.adversary.radius_scale)."""
    actor, critic = networks(act_dim, cfg)
    actor_tx, critic_tx = optimisers(cfg)
    k_actor, k_critic, key = jax.random.split(key, 3)
    obs, act = jnp.zeros((1, obs_dim)), jnp.zeros((1, act_dim))
    actor_params = actor.init(k_actor, obs)
    critic_params = critic.init(k_critic, obs, act)
    return State(
        actor=actor_params,
        actor_target=actor_params,
        critic=critic_params,
        critic_target=critic_params,
        actor_opt=actor_tx.init(actor_params),
        critic_opt=critic_tx.init(critic_params),
        step=jnp.zeros((), jnp.int32),
        key=key,
        **observation_fields(cfg.adversary, cfg.normalize_states, obs_mean, obs_std, radius, obs_bounds),
        act_dim=act_dim,
        actor_tx=actor_tx,
        critic_tx=critic_tx,
    )


def td3_target(
    state: State, batch: Batch, cfg: TD3Base, critic_bc: float, k_noise: jax.Array, k_adv: jax.Array,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The critics' regression target, with the clean and the (relaxed) next-state values it used.

    Target (ReBRAC Eq. 4 with RAORL's Eq. 7): r + gamma (1 - d) relax(Q'(s', a~) - beta ||a~ - a'||^2,
    Q'(adv(s'), a~_adv) - beta ||a~_pen - a'||^2, alpha) with a~ = clip(pi'(s') + noise), a~_adv and
    a~_pen chosen by ``cfg.adversary.action`` and ``penalty_at``; ``critic_bc`` = 0 is TD3's target.
    """
    actor, critic = networks(state.act_dim, cfg)
    adv_cfg = cfg.adversary
    noise = losses.target_policy_noise(k_noise, batch.actions.shape, cfg.policy_noise, cfg.noise_clip)

    def target_q(s: jax.Array, a: jax.Array) -> jax.Array:
        return critic.apply(state.critic_target, s, a).min(0)

    def next_action(s: jax.Array) -> jax.Array:
        return jnp.clip(actor.apply(state.actor_target, s) + noise, -1.0, 1.0)

    def policy_value(s: jax.Array) -> tuple[jax.Array, jax.Array]:
        a = next_action(s)
        return target_q(s, a), a

    def penalised(q: jax.Array, a: jax.Array) -> jax.Array:
        return q - critic_bc * losses.bc_penalty(a, batch.next_actions) if critic_bc else q

    if adv_cfg.enabled:
        # value_fn is the adversarial term as it will be evaluated at adv(s'), so FGSM follows its
        # gradient: with the clean action a~(s') held fixed, or through the target actor
        if adv_cfg.action == "clean":
            a_next = next_action(batch.next_observations)

            def value_fn(s: jax.Array) -> tuple[jax.Array, jax.Array]:
                return target_q(s, a_next), a_next
        else:
            value_fn = policy_value
        bounds = (state.adv_low, state.adv_high)
        adv_obs, q_clean, a_clean = adversary.perturb_and_value(
            k_adv, batch.next_observations, value_fn, state.adv_eps, adv_cfg, bounds
        )
        q_adv, a_adv = value_fn(adv_obs)
        clean_v = penalised(q_clean, a_clean)
        adv_v = penalised(q_adv, a_clean if adv_cfg.penalty_at == "clean" else a_adv)
        next_v = adversary.relax(clean_v, adv_v, adv_cfg.alpha)
    else:
        clean_v = next_v = penalised(*policy_value(batch.next_observations))
    return batch.rewards + cfg.gamma * (1.0 - batch.dones) * next_v, clean_v, next_v


def critic_step(state: State, batch: Batch, cfg: TD3Base, target: jax.Array) -> tuple[Any, Any, dict[str, jax.Array]]:
    """One Adam step of every critic on its squared error to ``target``: (critic params, Adam state, metrics)."""
    _, critic = networks(state.act_dim, cfg)

    def critic_loss(params: Any) -> tuple[jax.Array, jax.Array]:
        q = critic.apply(params, batch.observations, batch.actions)
        return losses.ensemble_mse(q, target).sum(), q

    (loss, q), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critic)
    updates, opt = state.critic_tx.update(grads, state.critic_opt, state.critic)
    return optax.apply_updates(state.critic, updates), opt, {"critic_loss": loss, "q_mean": q.min(0).mean()}


def policy_step(
    state: State, batch: Batch, cfg: TD3Base, critic_params: Any, objective: ActorObjective,
) -> tuple[Any, Any, dict[str, jax.Array]]:
    """One Adam step of the actor on ``objective`` against the critics ``critic_params``: (params, Adam state, metrics)."""
    actor, critic = networks(state.act_dim, cfg)

    def actor_loss(params: Any) -> tuple[jax.Array, jax.Array]:
        pi = actor.apply(params, batch.observations)
        return objective(critic.apply(critic_params, batch.observations, pi), pi, batch.actions), pi

    (loss, pi), grads = jax.value_and_grad(actor_loss, has_aux=True)(state.actor)
    updates, opt = state.actor_tx.update(grads, state.actor_opt, state.actor)
    return (optax.apply_updates(state.actor, updates), opt,
            {"actor_loss": loss, "bc_mse": losses.bc_penalty(pi, batch.actions).mean()})


def td3_update(
    state: State, batch: Batch, cfg: TD3Base, actor_objective: ActorObjective, critic_bc: float,
    actor_step: bool | None = None,
) -> tuple[State, dict[str, jax.Array]]:
    """One TD3-family update: :func:`td3_target`, :func:`critic_step`, then on delayed-update steps
    :func:`policy_step` and the Polyak move of both targets; ``critic_bc`` > 0 is ReBRAC's target.

    ``actor_step`` None decides the delayed actor update from ``state.step`` (computing the actor
    step and keeping it only every ``policy_freq`` steps); True / False fix it statically, which
    lets the train loop skip the actor's work on critic-only steps (the actor metrics are then
    absent from the returned dict).
    """
    # the same three-way split with the adversary on or off keeps the two runs on the same noise
    key, k_noise, k_adv = jax.random.split(state.key, 3)
    target, clean_v, next_v = td3_target(state, batch, cfg, critic_bc, k_noise, k_adv)
    critic_params, critic_opt, critic_metrics = critic_step(state, batch, cfg, target)
    metrics = {**critic_metrics, "target_mean": target.mean(), "adv_value_drop": (clean_v - next_v).mean()}
    if actor_step is False:
        return state.replace(critic=critic_params, critic_opt=critic_opt, step=state.step + 1, key=key), metrics

    actor_params, actor_opt, actor_metrics = policy_step(state, batch, cfg, critic_params, actor_objective)
    # Under the train loop's vmap a lax.cond on the step would run both branches anyway, so with
    # a dynamic decision the actor step is always computed and kept only on delayed-update steps.
    do_actor = True if actor_step else state.step % cfg.policy_freq == 0

    def keep_if(new: Any, old: Any) -> Any:
        if actor_step:
            return new
        return jax.tree_util.tree_map(lambda n, o: jnp.where(do_actor, n, o), new, old)

    new_state = state.replace(
        actor=keep_if(actor_params, state.actor),
        actor_opt=keep_if(actor_opt, state.actor_opt),
        actor_target=keep_if(optax.incremental_update(actor_params, state.actor_target, cfg.tau), state.actor_target),
        critic=critic_params,
        critic_opt=critic_opt,
        critic_target=keep_if(optax.incremental_update(critic_params, state.critic_target, cfg.tau), state.critic_target),
        step=state.step + 1,
        key=key,
    )
    return new_state, metrics | actor_metrics


def update(state: State, batch: Batch, cfg: Config, actor_step: bool | None = None) -> tuple[State, dict[str, jax.Array]]:
    """One TD3+BC update: actor loss on the first critic (Fujimoto & Gu 2021, Eq. 3), plain TD3 target."""

    def objective(q: jax.Array, pi: jax.Array, data_actions: jax.Array) -> jax.Array:
        return losses.td3bc_actor_loss(q[0], pi, data_actions, cfg.td3_alpha)

    return td3_update(state, batch, cfg, objective, critic_bc=0.0, actor_step=actor_step)


def act(state: State, raw_obs: jax.Array, cfg: TD3Base) -> jax.Array:
    """Deterministic action pi(s) for raw observations."""
    actor, _ = networks(state.act_dim, cfg)
    return actor.apply(state.actor, network_obs(raw_obs, state.obs_mean, state.obs_std))


def q_value(state: State, raw_obs: jax.Array, action: jax.Array, cfg: TD3Base) -> jax.Array:
    """min_i Q_i(s, a) of the online critics for raw observations, shape (B,)."""
    _, critic = networks(state.act_dim, cfg)
    return critic.apply(state.critic, network_obs(raw_obs, state.obs_mean, state.obs_std), action).min(0)


def actor_params(state: State) -> Any:
    """The actor's flax variables (what export saves)."""
    return state.actor
