"""SAC-N (An et al. 2021): soft actor-critic with an ensemble of N critics and the min over it, with the RAORL target.

One update, in RORL's order (its public trainer, which SAC-N and RORL share): every loss is taken at the
parameters before the update, then the entropy weight, the actor and the critics each take one Adam step and the
target critics move by Polyak averaging (every update, no target actor):

    actor:   mean_b(alpha * log pi(a~|s) - min_i Q_i(s, a~)),  a~ ~ pi(.|s) reparameterised
    alpha:   -mean_b(log alpha * (log pi(a~|s) + H_target)),   H_target = -act_dim by default
    critics: sum_i mean_b (Q_i(s, a) - y)^2,  y = r + gamma (1 - d) (min_i Q'_i(s', a') - alpha log pi(a'|s'))

with a' ~ pi(.|s') sampled afresh. RAORL relaxes the soft next-state value V(s') = min_i Q'_i(s', a') -
alpha log pi(a'|s') (paper Eq. 7): y = r + gamma (1 - d) relax(V(s'), V(adv(s')), alpha_adv), the action held at
a' (``action: clean``) or re-sampled at adv(s') with the same noise (``perturbed``).

:func:`sac_update` takes optional extra terms for the actor's and the critics' losses; :mod:`raorl.algos.rorl`
adds RORL's three there. The critic that ``q_value`` exposes (to the min-Q attack) is the ensemble mean, as
RORL's attacker reads it; the losses use the min.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Annotated, Any

import jax
import jax.numpy as jnp
import optax
from flax import struct
from flax.traverse_util import flatten_dict, unflatten_dict

from raorl import adversary, losses
from raorl.algos.common import AlgoConfig, network_obs, observation_fields
from raorl.networks import CriticEnsemble, TanhGaussianActor, tanh_gaussian_sample
from raorl.validation import AtLeastOne, NonEmpty, Positive

if TYPE_CHECKING:
    from raorl.data import Batch

SCHEDULE_USES_TOTAL_STEPS = False
"""No schedule depends on total_steps (RORL's OOD weight decays per update, not over the run)."""

Extra = tuple[jax.Array, dict[str, jax.Array]]
ActorTerm = Callable[[Any, tuple[jax.Array, jax.Array], jax.Array], Extra]
"""(actor params, (mean, log_std) of pi(.|s) from the loss's forward pass, key) -> (added loss, metrics)."""
CriticTerm = Callable[[Any, jax.Array, jax.Array], Extra]
"""(critic params, Q_i(s, a) of every critic (num_critics, B) from the loss's forward pass, key) -> (added loss, metrics)."""


@dataclass(frozen=True)
class Config(AlgoConfig):
    """SAC-N with RORL's published settings (its trainer's defaults and README command); per-dataset files in configs/sac_n/."""

    hidden_dims: Annotated[tuple[AtLeastOne, ...], NonEmpty] = (256, 256, 256)
    """Hidden layer widths of the actor and of every critic (RORL: 3 x 256)."""
    num_critics: AtLeastOne = 10
    """Size of the critic ensemble N (RORL's README: 10; "RORL-2" in the RAORL paper is 2)."""
    alpha_lr: Positive = 3e-4
    """Adam learning rate of log alpha (RORL: the policy's rate)."""
    target_entropy: float | None = None
    """Entropy the automatic tuning aims at; None: -act_dim (SAC's heuristic, RORL)."""
    hidden_bias_init: float | None = 0.1
    """Constant init of hidden-layer biases (rlkit / RORL: 0.1); None: PyTorch's fan-in uniform."""
    normalize_states: bool = True
    """The train loop normalises states with the dataset's mean and std (RORL's README runs with --norm_input)."""


class State(struct.PyTreeNode):
    """Everything a SAC-N update changes, the optimisers that change it, and the observation statistics."""

    actor: Any
    critic: Any
    critic_target: Any
    log_alpha: jax.Array
    """log of the entropy weight alpha (initially 0: alpha = 1, as rlkit)."""
    actor_opt: Any
    critic_opt: Any
    alpha_opt: Any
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
    alpha_tx: optax.GradientTransformation = struct.field(pytree_node=False)
    """The optimisers of :func:`optimisers` (static: not in checkpoints, which hold their moments)."""


def networks(act_dim: int, cfg: Config) -> tuple[TanhGaussianActor, CriticEnsemble]:
    """RORL's networks: a tanh-Gaussian actor with a state-dependent std (output init U(+-1e-3)) and N critics
    (output init U(+-3e-3)), hidden biases 0.1, no LayerNorm."""
    return (TanhGaussianActor(act_dim, cfg.hidden_dims, state_dependent_std=True, out_scale=1e-3,
                              bias_const=cfg.hidden_bias_init),
            CriticEnsemble(cfg.hidden_dims, layer_norm=False, num_critics=cfg.num_critics, bias_const=cfg.hidden_bias_init))


@cache
def optimisers(cfg: Config) -> tuple[optax.GradientTransformation, ...]:
    """Actor, critic and log-alpha Adam, built once per config: states of equal configs share them (one jit trace)."""
    return optax.adam(cfg.actor_lr), optax.adam(cfg.critic_lr), optax.adam(cfg.alpha_lr)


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
    """Fresh networks (target critics equal to the critics), alpha = 1 and optimiser states; ``radius`` is the raw
    per-dimension scale of the adversary's radius (raorl.adversary.radius_scale)."""
    actor, critic = networks(act_dim, cfg)
    actor_tx, critic_tx, alpha_tx = optimisers(cfg)
    k_actor, k_critic, key = jax.random.split(key, 3)
    obs, act = jnp.zeros((1, obs_dim)), jnp.zeros((1, act_dim))
    actor_params = actor.init(k_actor, obs)
    critic_params = critic.init(k_critic, obs, act)
    log_alpha = jnp.zeros((), jnp.float32)
    return State(
        actor=actor_params,
        critic=critic_params,
        critic_target=critic_params,
        log_alpha=log_alpha,
        actor_opt=actor_tx.init(actor_params),
        critic_opt=critic_tx.init(critic_params),
        alpha_opt=alpha_tx.init(log_alpha),
        step=jnp.zeros((), jnp.int32),
        key=key,
        **observation_fields(cfg.adversary, cfg.normalize_states, obs_mean, obs_std, radius, obs_bounds),
        act_dim=act_dim,
        actor_tx=actor_tx,
        critic_tx=critic_tx,
        alpha_tx=alpha_tx,
    )


def target_entropy(cfg: Config, act_dim: int) -> float:
    return -float(act_dim) if cfg.target_entropy is None else cfg.target_entropy


def soft_target(
    state: State, batch: Batch, cfg: Config, alpha: jax.Array, k_next: jax.Array, k_adv: jax.Array,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The critics' target r + gamma (1 - d) relax(V(s'), V(adv(s')), alpha_adv) with the soft value
    V(s) = min_i Q'_i(s, a') - alpha log pi(a'|s) (SAC-N; paper Eq. 7 for the relaxation), and the clean and relaxed
    next-state values it used."""
    actor, critic = networks(state.act_dim, cfg)
    adv_cfg = cfg.adversary

    def sample(s: jax.Array) -> tuple[jax.Array, jax.Array]:
        # the same key at s' and at adv(s'): the perturbed action re-uses the clean one's noise
        return tanh_gaussian_sample(k_next, *actor.apply(state.actor, s))

    def soft_value(s: jax.Array, a: jax.Array, logp: jax.Array) -> jax.Array:
        return critic.apply(state.critic_target, s, a).min(0) - alpha * logp

    a_next, logp_next = sample(batch.next_observations)
    if adv_cfg.enabled:
        if adv_cfg.action == "clean":
            def value_fn(s: jax.Array) -> tuple[jax.Array, None]:
                return soft_value(s, a_next, logp_next), None
        else:
            def value_fn(s: jax.Array) -> tuple[jax.Array, None]:
                return soft_value(s, *sample(s)), None
        bounds = (state.adv_low, state.adv_high)
        adv_obs, clean_v, _ = adversary.perturb_and_value(k_adv, batch.next_observations, value_fn, state.adv_eps,
                                                          adv_cfg, bounds)
        next_v = adversary.relax(clean_v, value_fn(adv_obs)[0], adv_cfg.alpha)
    else:
        clean_v = next_v = soft_value(batch.next_observations, a_next, logp_next)
    # not differentiated: losses.ensemble_mse holds the target, as for the other bases
    return batch.rewards + cfg.gamma * (1.0 - batch.dones) * next_v, clean_v, next_v


def sac_update(
    state: State, batch: Batch, cfg: Config, actor_term: ActorTerm | None = None, critic_term: CriticTerm | None = None,
) -> tuple[State, dict[str, jax.Array]]:
    """One SAC-N update (module doc) with optional extra loss terms for the actor and the critics (RORL's)."""
    actor, critic = networks(state.act_dim, cfg)
    # a fixed split whether or not the adversary or the extra terms are used: runs differing only there share noise
    key, k_pi, k_next, k_adv, k_actor_term, k_critic_term = jax.random.split(state.key, 6)
    alpha = jnp.exp(state.log_alpha)
    target, clean_v, next_v = soft_target(state, batch, cfg, alpha, k_next, k_adv)

    def actor_loss(params: Any) -> tuple[jax.Array, tuple[jax.Array, jax.Array, dict[str, jax.Array]]]:
        mean, log_std = actor.apply(params, batch.observations)
        a, logp = tanh_gaussian_sample(k_pi, mean, log_std)
        q = critic.apply(state.critic, batch.observations, a).min(0)
        base = losses.sac_actor_loss(logp, q, alpha)
        extra, m = actor_term(params, (mean, log_std), k_actor_term) if actor_term else (0.0, {})
        return base + extra, (base, logp, m)

    (_, (a_loss, logp, actor_metrics)), a_grads = jax.value_and_grad(actor_loss, has_aux=True)(state.actor)

    def critic_loss(params: Any) -> tuple[jax.Array, tuple[jax.Array, jax.Array, dict[str, jax.Array]]]:
        q = critic.apply(params, batch.observations, batch.actions)
        base = losses.ensemble_mse(q, target).sum()
        extra, m = critic_term(params, q, k_critic_term) if critic_term else (0.0, {})
        return base + extra, (base, q, m)

    (_, (c_loss, q, critic_metrics)), c_grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critic)
    al_loss, al_grad = jax.value_and_grad(losses.sac_alpha_loss)(state.log_alpha, logp,
                                                                 target_entropy(cfg, state.act_dim))

    a_updates, actor_opt = state.actor_tx.update(a_grads, state.actor_opt, state.actor)
    c_updates, critic_opt = state.critic_tx.update(c_grads, state.critic_opt, state.critic)
    al_updates, alpha_opt = state.alpha_tx.update(al_grad, state.alpha_opt, state.log_alpha)
    critic_params = optax.apply_updates(state.critic, c_updates)
    new_state = state.replace(
        actor=optax.apply_updates(state.actor, a_updates),
        critic=critic_params,
        critic_target=optax.incremental_update(critic_params, state.critic_target, cfg.tau),
        log_alpha=optax.apply_updates(state.log_alpha, al_updates),
        actor_opt=actor_opt,
        critic_opt=critic_opt,
        alpha_opt=alpha_opt,
        step=state.step + 1,
        key=key,
    )
    metrics = {
        "critic_loss": c_loss,
        "actor_loss": a_loss,
        "alpha_loss": al_loss,
        "alpha": alpha,
        "entropy": -logp.mean(),
        "q_mean": q.min(0).mean(),
        "q_std": q.std(0).mean(),
        "target_mean": target.mean(),
        "adv_value_drop": (clean_v - next_v).mean(),
    }
    return new_state, metrics | actor_metrics | critic_metrics


def update(state: State, batch: Batch, cfg: Config) -> tuple[State, dict[str, jax.Array]]:
    """One SAC-N update (An et al. 2021) with the relaxed target."""
    return sac_update(state, batch, cfg)


def act(state: State, raw_obs: jax.Array, cfg: Config) -> jax.Array:
    """Deterministic action tanh(mean) for raw observations (RORL's evaluation policy)."""
    actor, _ = networks(state.act_dim, cfg)
    mean, _ = actor.apply(state.actor, network_obs(raw_obs, state.obs_mean, state.obs_std))
    return jnp.tanh(mean)


def q_value(state: State, raw_obs: jax.Array, action: jax.Array, cfg: Config) -> jax.Array:
    """mean_i Q_i(s, a) of the online critics for raw observations, shape (B,): the critic RORL's min-Q attacker
    reads (its ``noise_min_Q`` averages the ensemble), so the attacks match RORL's evaluation."""
    _, critic = networks(state.act_dim, cfg)
    return critic.apply(state.critic, network_obs(raw_obs, state.obs_mean, state.obs_std), action).mean(0)


def actor_params(state: State) -> Any:
    """The actor's flax variables with the output layer cut to the mean head: what export saves, so the deployed
    actor computes tanh(mean), the deterministic action."""
    flat = flatten_dict(state.actor)
    last = max((path for path in flat if path[-2].startswith("Dense_")), key=lambda p: int(p[-2].split("_")[1]))[:-1]
    for leaf in ("kernel", "bias"):
        flat[(*last, leaf)] = flat[(*last, leaf)][..., : state.act_dim]
    return unflatten_dict(flat)
