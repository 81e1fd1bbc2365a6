"""RORL's own update, ported op by op to float64 jax.numpy, and its comparison with raorl's (docs/rorl.md).

The port follows one call of RORL's ``SACTrainer.train_from_torch`` (Yang et al. 2022, "RORL: Robust Offline
Reinforcement Learning via Conservative Smoothing"; its public repository, lifelong_rl/trainers/q_learning/sac.py)
with the networks RORL trains there (``TanhGaussianPolicy``, ``ParallelizedEnsembleFlattenMLP``), rlkit's
``TanhNormal``, and torch 1.7's ``Normal``, Normal-Normal KL, ``Tensor.std``, ``Tensor.repeat`` and ``Adam`` (the
torch RORL pins). Everything is kept in RORL's layout, not raorl's: torch ``Linear`` weights (out, in) with separate
mean and log-std output layers of the policy, ensemble weights (E, in, out) and biases (E, 1, out), rewards and
terminals (B, 1), log alpha of shape (1,). RORL runs here without ``norm_input`` (its ``obs_std`` is then 1): the
batches are raorl's, already in network units.

torch's random numbers are replaced by given draws (:class:`Draws`); :func:`raorl_draws` takes them from the keys
raorl's update splits, so both updates see the same noise. Gradients are jax's (autograd's role); a ``.detach()``
of RORL's is a value computed outside the differentiated function or a ``stop_gradient``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import Any, Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from raorl.algos import rorl
from raorl.data import Batch

from tests.algos.test_algos import fresh_state, random_batches, tiny_config

LOG_SIG_MIN, LOG_SIG_MAX = -5.0, 2.0
"""The clamp of the policy's log-std (RORL's tanh_gaussian_policy.py)."""
TANH_NORMAL_EPSILON = 1e-6
"""What rlkit's ``TanhNormal.log_prob`` adds inside log(1 - tanh(u)^2)."""
ADAM_BETAS, ADAM_EPS = (0.9, 0.999), 1e-8
"""torch Adam's defaults, which RORL's trainer keeps."""

Params = dict[str, dict[str, jax.Array]]
"""One network in RORL's layout: {layer name: {parameter name: array}} with RORL's names (fc0, ..., last_fc)."""


class Draws(NamedTuple):
    """The random numbers of one RORL update, where RORL draws them from torch's generator."""

    policy_noise: jax.Array
    """N(0, 1) of the reparameterised policy sample at s (``TanhNormal.rsample``), (B, act_dim)."""
    next_noise: jax.Array
    """N(0, 1) of the policy sample at s' for the target (``TanhNormal.sample``), (B, act_dim)."""
    policy_smooth_uniform: jax.Array
    """U(0, 1) of ``_get_noised_obs`` in policy smoothing (``torch.rand(num_samples, obs_dim)``)."""
    q_smooth_uniform: jax.Array
    """U(0, 1) of ``_get_noised_obs`` in Q smoothing, (num_samples, obs_dim)."""
    ood_uniform: jax.Array
    """U(0, 1) of ``_get_noised_obs`` in the OOD term, (num_samples, obs_dim)."""
    ood_noise: jax.Array
    """N(0, 1) of the policy's actions at the OOD states (``TanhNormal.sample``), (B * num_samples, act_dim)."""


@partial(jax.jit, static_argnums=(1, 2, 3, 4))
def raorl_draws(key: jax.Array, batch_size: int, obs_dim: int, act_dim: int, num_samples: int) -> tuple[Draws, jax.Array]:
    """The draws raorl's RORL update takes from ``key`` (its state's key), and the key it leaves for the next update.

    The splits of :func:`raorl.algos.sac_n.sac_update` (six keys: next, policy sample, target sample, adversary,
    actor term, critic term) and of :func:`raorl.algos.rorl.update`'s critic term (Q smoothing, OOD offsets, OOD
    actions); a change there shows here as a failed comparison."""
    key, k_pi, k_next, _, k_actor_term, k_critic_term = jax.random.split(key, 6)
    k_smooth, k_ood, k_ood_action = jax.random.split(k_critic_term, 3)
    offsets = (num_samples, obs_dim)
    return Draws(
        policy_noise=jax.random.normal(k_pi, (batch_size, act_dim), jnp.float64),
        next_noise=jax.random.normal(k_next, (batch_size, act_dim), jnp.float64),
        policy_smooth_uniform=jax.random.uniform(k_actor_term, offsets, jnp.float64),
        q_smooth_uniform=jax.random.uniform(k_smooth, offsets, jnp.float64),
        ood_uniform=jax.random.uniform(k_ood, offsets, jnp.float64),
        ood_noise=jax.random.normal(k_ood_action, (batch_size * num_samples, act_dim), jnp.float64),
    ), key


@dataclass(frozen=True)
class Settings:
    """The ``SACTrainer`` arguments one update reads, as RORL runs it: automatic entropy tuning on, target period 1,
    no eta, no max-Q or deterministic backup, reward_scale 1 (raorl scales rewards when it loads the data)."""

    discount: float
    soft_target_tau: float
    policy_lr: float
    """RORL's rate of the policy and of log alpha (one argument for both)."""
    qf_lr: float
    target_entropy: float
    num_samples: int
    policy_smooth_eps: float
    policy_smooth_reg: float
    q_smooth_eps: float
    q_smooth_reg: float
    q_smooth_tau: float
    q_ood_eps: float
    q_ood_reg: float
    q_ood_uncertainty_reg_min: float
    q_ood_uncertainty_decay: float
    exact_log_prob: bool
    """True: log(1 - tanh(u)^2) exactly, as raorl; False: rlkit's log(1 - tanh(u)^2 + 1e-6), as RORL runs."""


def settings_from(cfg: rorl.Config, act_dim: int, exact_log_prob: bool) -> Settings:
    """RORL's trainer arguments for a raorl RORL config (which has a separate alpha rate; here it must equal the
    policy's, RORL's single ``policy_lr``)."""
    if cfg.alpha_lr != cfg.actor_lr:
        raise ValueError(f"alpha_lr={cfg.alpha_lr} != actor_lr={cfg.actor_lr}: RORL has one rate for both")
    return Settings(
        discount=cfg.gamma, soft_target_tau=cfg.tau, policy_lr=cfg.actor_lr, qf_lr=cfg.critic_lr,
        target_entropy=-float(act_dim) if cfg.target_entropy is None else cfg.target_entropy,
        num_samples=cfg.num_samples, policy_smooth_eps=cfg.policy_smooth_eps, policy_smooth_reg=cfg.policy_smooth_reg,
        q_smooth_eps=cfg.q_smooth_eps, q_smooth_reg=cfg.q_smooth_reg, q_smooth_tau=cfg.q_smooth_tau,
        q_ood_eps=cfg.q_ood_eps, q_ood_reg=cfg.q_ood_reg, q_ood_uncertainty_reg_min=cfg.q_ood_uncertainty_reg_min,
        q_ood_uncertainty_decay=cfg.q_ood_uncertainty_decay, exact_log_prob=exact_log_prob,
    )


class AdamState(NamedTuple):
    """torch Adam's per-parameter state (the step count is the same for every parameter of one optimiser)."""

    step: int
    exp_avg: Any
    exp_avg_sq: Any


def adam_init(params: Any) -> AdamState:
    """torch Adam's state before its first step: zero moments."""
    return AdamState(0, jax.tree.map(jnp.zeros_like, params), jax.tree.map(jnp.zeros_like, params))


@jax.jit
def _adam_arrays(params: Any, grads: Any, exp_avg: Any, exp_avg_sq: Any, step_size: float,
                 bias_correction2_sqrt: float) -> tuple[Any, Any, Any]:
    """:func:`adam_step`'s array work, compiled (the bias corrections come in as values)."""
    beta1, beta2 = ADAM_BETAS
    exp_avg = jax.tree.map(lambda m, g: m * beta1 + (1 - beta1) * g, exp_avg, grads)
    exp_avg_sq = jax.tree.map(lambda v, g: v * beta2 + (1 - beta2) * g * g, exp_avg_sq, grads)
    new = jax.tree.map(lambda p, m, v: p + -step_size * m / (jnp.sqrt(v) / bias_correction2_sqrt + ADAM_EPS),
                       params, exp_avg, exp_avg_sq)
    return new, exp_avg, exp_avg_sq


def adam_step(params: Any, grads: Any, state: AdamState, lr: float) -> tuple[Any, AdamState]:
    """torch 1.7's ``Adam.step``: the moments, then p - lr / (1 - beta1^t) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps),
    the bias corrections in Python floats, as torch computes them."""
    beta1, beta2 = ADAM_BETAS
    step = state.step + 1
    new, exp_avg, exp_avg_sq = _adam_arrays(params, grads, state.exp_avg, state.exp_avg_sq, lr / (1 - beta1**step),
                                            math.sqrt(1 - beta2**step))
    return new, AdamState(step, exp_avg, exp_avg_sq)


@jax.jit
def soft_update_from_to(source: Params, target: Params, tau: float) -> Params:
    """rlkit's ``soft_update_from_to``: target * (1 - tau) + source * tau, parameter by parameter."""
    return jax.tree.map(lambda t, s: t * (1.0 - tau) + s * tau, target, source)


class Trainer(NamedTuple):
    """What one ``train_from_torch`` call reads and changes: the networks, log alpha, the optimisers and the OOD
    weight (an attribute RORL's trainer lowers after each update)."""

    policy: Params
    qfs: Params
    target_qfs: Params
    log_alpha: jax.Array
    alpha_opt: AdamState
    policy_opt: AdamState
    qfs_opt: AdamState
    q_ood_uncertainty_reg: float


def torch_repeat(x: jax.Array, *sizes: int) -> jax.Array:
    """torch's ``Tensor.repeat``: the whole tensor tiled ``sizes`` times along each axis (numpy's tile, not repeat)."""
    return jnp.tile(x, sizes)


def linear(x: jax.Array, layer: dict[str, jax.Array]) -> jax.Array:
    """torch's ``nn.Linear``: x W^T + b with W (out, in)."""
    return x @ layer["weight"].T + layer["bias"]


def policy_forward(policy: Params, obs: jax.Array) -> tuple[jax.Array, jax.Array]:
    """``TanhGaussianPolicy.forward`` up to the distribution: ReLU hidden layers, then the mean layer and the clamped
    log-std layer."""
    h = obs
    for i in range(len(policy) - 2):
        h = jax.nn.relu(linear(h, policy[f"fc{i}"]))
    log_std = jnp.clip(linear(h, policy["last_fc_log_std"]), LOG_SIG_MIN, LOG_SIG_MAX)
    return linear(h, policy["last_fc"]), log_std


def ensemble_forward(qfs: Params, obs: jax.Array, actions: jax.Array) -> jax.Array:
    """``ParallelizedEnsembleFlattenMLP.forward`` of 2-D inputs: [s, a] repeated over the ensemble, then
    h W + b per member; output (E, N, 1)."""
    num_qs = qfs["last_fc"]["W"].shape[0]
    h = torch_repeat(jnp.concatenate([obs, actions], axis=-1)[None], num_qs, 1, 1)
    for i in range(len(qfs) - 1):
        h = jax.nn.relu(h @ qfs[f"fc{i}"]["W"] + qfs[f"fc{i}"]["b"])
    return h @ qfs["last_fc"]["W"] + qfs["last_fc"]["b"]


def ensemble_min(qfs: Params, obs: jax.Array, actions: jax.Array) -> jax.Array:
    """``ParallelizedEnsembleFlattenMLP.sample``: the min over the ensemble, (N, 1)."""
    return jnp.min(ensemble_forward(qfs, obs, actions), axis=0)


def normal_log_prob(value: jax.Array, loc: jax.Array, scale: jax.Array) -> jax.Array:
    """torch's ``Normal.log_prob``: -(x - mu)^2 / (2 sigma^2) - log sigma - log sqrt(2 pi)."""
    return -((value - loc) ** 2) / (2 * scale**2) - jnp.log(scale) - math.log(math.sqrt(2 * math.pi))


def tanh_normal_log_prob(action: jax.Array, pre_tanh: jax.Array, mean: jax.Array, std: jax.Array,
                         exact: bool) -> jax.Array:
    """rlkit's ``TanhNormal.log_prob`` given the pre-tanh value, summed over the action (SAC's change of variables,
    Haarnoja et al. 2018, Eq. 21), (N, 1). rlkit subtracts log(1 - a^2 + 1e-6); ``exact`` subtracts
    log(1 - tanh(u)^2) = 2 (log 2 - log(e^u + e^-u)) instead."""
    if exact:
        log_det = 2.0 * (math.log(2.0) - jnp.logaddexp(pre_tanh, -pre_tanh))
    else:
        log_det = jnp.log(1 - action * action + TANH_NORMAL_EPSILON)
    return jnp.sum(normal_log_prob(pre_tanh, mean, std) - log_det, axis=1, keepdims=True)


def kl_normal_normal(p_loc: jax.Array, p_scale: jax.Array, q_loc: jax.Array, q_scale: jax.Array) -> jax.Array:
    """torch's KL(p || q) of two Normals: (r + ((mu_p - mu_q) / sigma_q)^2 - 1 - log r) / 2, r = (sigma_p / sigma_q)^2."""
    var_ratio = (p_scale / q_scale) ** 2
    t1 = ((p_loc - q_loc) / q_scale) ** 2
    return 0.5 * (var_ratio + t1 - 1 - jnp.log(var_ratio))


def torch_std(x: jax.Array, axis: int) -> jax.Array:
    """torch's ``Tensor.std``: the unbiased (n - 1) standard deviation."""
    centred = x - jnp.mean(x, axis=axis, keepdims=True)
    return jnp.sqrt(jnp.sum(centred**2, axis=axis) / (x.shape[axis] - 1))


def repeat_state_major(x: jax.Array, size: int) -> jax.Array:
    """``x.reshape(-1, 1, A).repeat(1, size, 1).reshape(-1, A)``: each row ``size`` times in place."""
    return torch_repeat(x.reshape(-1, 1, x.shape[-1]), 1, size, 1).reshape(-1, x.shape[-1])


def noised_obs(obs: jax.Array, uniform: jax.Array, eps: float) -> jax.Array:
    """``SACTrainer._get_noised_obs``: offsets 2 eps (U - 0.5) shared by the batch, state-major (row b * size + k is
    s_b + delta_k), in RORL's repeat-and-reshape layout."""
    (m, n), size = obs.shape, uniform.shape[0]
    delta_s = 2 * eps * (uniform - 0.5)
    return repeat_state_major(obs, size) + torch_repeat(delta_s.reshape(1, size, n), m, 1, 1).reshape(-1, n)


def max_over_samples(loss: jax.Array) -> jax.Array:
    """RORL's worst case over the perturbed copies (Eqs. 3-4): each row's entry at its argmax, averaged, (M, size)."""
    return jnp.take_along_axis(loss, jnp.argmax(loss, axis=1)[:, None], axis=1).mean()


@partial(jax.jit, static_argnames=("s", "ood_on"))
def losses_and_gradients(
    trainer: Trainer, batch: dict[str, jax.Array], draws: Draws, s: Settings, ood_on: bool,
) -> tuple[dict[str, jax.Array], tuple[jax.Array, Params, Params]]:
    """The losses of ``train_from_torch`` at the parameters before the update, under raorl's metric names (the SAC
    actor loss, the weighted policy-smoothing loss of Eq. 4, the alpha loss, the TD loss summed over the ensemble,
    the weighted Q-smoothing loss of Eq. 3 and OOD loss of Eq. 5), and the gradients of log alpha, the policy and
    the Q ensemble. ``ood_on``: RORL's test of its OOD weight, which is a Python float there (compiled: one
    program for the whole comparison instead of every small op compiled on its own)."""
    obs, next_obs, actions = batch["observations"], batch["next_observations"], batch["actions"]
    alpha = jnp.exp(trainer.log_alpha)
    size = s.num_samples

    def policy_loss_fn(policy: Params) -> tuple[jax.Array, dict[str, jax.Array]]:
        mean, log_std = policy_forward(policy, obs)
        std = jnp.exp(log_std)
        pre_tanh = mean + std * draws.policy_noise
        new_obs_actions = jnp.tanh(pre_tanh)
        log_pi = tanh_normal_log_prob(new_obs_actions, pre_tanh, mean, std, s.exact_log_prob)
        sac_loss = (alpha * log_pi - ensemble_min(trainer.qfs, obs, new_obs_actions)).mean()
        aux = {"log_pi": log_pi, "actor_loss": sac_loss}
        if not (s.policy_smooth_eps > 0 and s.policy_smooth_reg > 0):
            return sac_loss, aux
        noised_mean, noised_log_std = policy_forward(policy, noised_obs(obs, draws.policy_smooth_uniform,
                                                                        s.policy_smooth_eps))
        p = (repeat_state_major(mean, size), repeat_state_major(jnp.exp(log_std), size))
        q = (noised_mean, jnp.exp(noised_log_std))
        kl_loss = kl_normal_normal(*p, *q).sum(axis=-1) + kl_normal_normal(*q, *p).sum(axis=-1)
        smooth = s.policy_smooth_reg * max_over_samples(kl_loss.reshape(obs.shape[0], size))
        return sac_loss + smooth, {**aux, "policy_smooth_loss": smooth}

    (_, policy_aux), policy_grads = jax.value_and_grad(policy_loss_fn, has_aux=True)(trainer.policy)
    log_pi = jax.lax.stop_gradient(policy_aux.pop("log_pi"))

    def alpha_loss_fn(log_alpha: jax.Array) -> jax.Array:
        return -(log_alpha * (log_pi + s.target_entropy)).mean()

    alpha_loss, alpha_grad = jax.value_and_grad(alpha_loss_fn)(trainer.log_alpha)

    # the target (detached in RORL): a fresh, not reparameterised sample at s'
    next_mean, next_log_std = policy_forward(trainer.policy, next_obs)
    next_std = jnp.exp(next_log_std)
    next_pre_tanh = next_mean + next_std * draws.next_noise
    new_next_actions = jnp.tanh(next_pre_tanh)
    new_log_pi = tanh_normal_log_prob(new_next_actions, next_pre_tanh, next_mean, next_std, s.exact_log_prob)
    target_q_values = ensemble_min(trainer.target_qfs, next_obs, new_next_actions) - alpha * new_log_pi
    q_target = batch["rewards"] + (1.0 - batch["terminals"]) * s.discount * target_q_values

    def qfs_loss_fn(qfs: Params) -> tuple[jax.Array, dict[str, jax.Array]]:
        qs_pred = ensemble_forward(qfs, obs, actions)
        qfs_loss = ((qs_pred - q_target[None]) ** 2).mean(axis=(1, 2)).sum()
        total, aux = qfs_loss, {"critic_loss": qfs_loss}
        if s.q_smooth_eps > 0 and s.q_smooth_reg > 0:
            noised = noised_obs(obs, draws.q_smooth_uniform, s.q_smooth_eps)
            diff = ensemble_forward(qfs, noised, repeat_state_major(actions, size)) - torch_repeat(qs_pred, 1, size, 1)
            pos, neg = jnp.maximum(diff, 0.0), jnp.minimum(diff, 0.0)
            noise_q_loss = (1 - s.q_smooth_tau) * (pos**2).mean(axis=0) + s.q_smooth_tau * (neg**2).mean(axis=0)
            smooth = s.q_smooth_reg * max_over_samples(noise_q_loss.reshape(obs.shape[0], size))
            total, aux = total + smooth, {**aux, "q_smooth_loss": smooth}
        if ood_on:
            ood_states = noised_obs(obs, draws.ood_uniform, s.q_ood_eps)
            # a sample, not reparameterised: no gradient reaches the policy (nor would one here, qfs only)
            ood_mean, ood_log_std = policy_forward(trainer.policy, ood_states)
            ood_actions = jnp.tanh(ood_mean + jnp.exp(ood_log_std) * draws.ood_noise)
            ood_qs_pred = ensemble_forward(qfs, ood_states, ood_actions)
            ood_target = jax.lax.stop_gradient(ood_qs_pred - trainer.q_ood_uncertainty_reg
                                               * torch_std(ood_qs_pred, axis=0))
            ood = s.q_ood_reg * ((ood_target - ood_qs_pred) ** 2).mean()
            total, aux = total + ood, {**aux, "q_ood_loss": ood}
        return total, aux

    (_, qfs_aux), qfs_grads = jax.value_and_grad(qfs_loss_fn, has_aux=True)(trainer.qfs)
    return {**policy_aux, "alpha_loss": alpha_loss, **qfs_aux}, (alpha_grad, policy_grads, qfs_grads)


def train_from_torch(trainer: Trainer, batch: dict[str, jax.Array], draws: Draws,
                     s: Settings) -> tuple[Trainer, dict[str, jax.Array]]:
    """One RORL update in RORL's order: every loss at the parameters before the update
    (:func:`losses_and_gradients`), then one Adam step each for log alpha, the policy and the Q ensemble, then the
    target move and the OOD weight's decay. Returns the new trainer and the losses."""
    ood_weight = trainer.q_ood_uncertainty_reg
    ood_on = s.q_ood_reg > 0 and ood_weight > 0
    losses, (alpha_grad, policy_grads, qfs_grads) = losses_and_gradients(trainer, batch, draws, s, ood_on)
    log_alpha, alpha_opt = adam_step(trainer.log_alpha, alpha_grad, trainer.alpha_opt, s.policy_lr)
    policy, policy_opt = adam_step(trainer.policy, policy_grads, trainer.policy_opt, s.policy_lr)
    qfs, qfs_opt = adam_step(trainer.qfs, qfs_grads, trainer.qfs_opt, s.qf_lr)
    if ood_on:
        ood_weight = max(ood_weight - s.q_ood_uncertainty_decay, s.q_ood_uncertainty_reg_min)
    new = Trainer(policy, qfs, soft_update_from_to(qfs, trainer.target_qfs, s.soft_target_tau), log_alpha,
                  alpha_opt, policy_opt, qfs_opt, ood_weight)
    return new, losses


def _dense_layers(params: Any) -> list[dict[str, np.ndarray]]:
    """raorl's flax Dense layers of its one MLP (under the actor's or the critic ensemble's scopes), input first."""
    while "Dense_0" not in params:
        (params,) = params.values()
    return [jax.tree.map(np.asarray, params[f"Dense_{i}"]) for i in range(len(params))]


def policy_from_raorl(actor: Any, act_dim: int) -> Params:
    """raorl's actor in RORL's layout: torch (out, in) weights, its one output layer [mean | log_std] cut into
    RORL's ``last_fc`` and ``last_fc_log_std``."""
    *hidden, out = _dense_layers(actor)
    policy = {f"fc{i}": {"weight": d["kernel"].T, "bias": d["bias"]} for i, d in enumerate(hidden)}
    policy["last_fc"] = {"weight": out["kernel"][:, :act_dim].T, "bias": out["bias"][:act_dim]}
    policy["last_fc_log_std"] = {"weight": out["kernel"][:, act_dim:].T, "bias": out["bias"][act_dim:]}
    return policy


def qfs_from_raorl(critic: Any) -> Params:
    """raorl's critic ensemble in RORL's layout: W (E, in, out) as raorl's, b (E, 1, out)."""
    *hidden, out = _dense_layers(critic)
    names = [f"fc{i}" for i in range(len(hidden))] + ["last_fc"]
    return {name: {"W": d["kernel"], "b": d["bias"][:, None, :]} for name, d in zip(names, [*hidden, out])}


def networks_from_raorl(state: rorl.State) -> dict[str, Any]:
    """raorl's parameters in RORL's layout, keyed by the :class:`Trainer` fields they stand for."""
    return {"policy": policy_from_raorl(state.actor, state.act_dim), "qfs": qfs_from_raorl(state.critic),
            "target_qfs": qfs_from_raorl(state.critic_target), "log_alpha": np.reshape(state.log_alpha, (1,))}


def trainer_from_raorl(state: rorl.State, cfg: rorl.Config) -> Trainer:
    """A fresh RORL trainer with raorl's initial parameters (its optimisers fresh, as raorl's at step 0)."""
    if int(state.step) != 0:
        raise ValueError(f"state.step={int(state.step)}: the port starts from raorl's initial state")
    nets = networks_from_raorl(state)
    return Trainer(**nets, alpha_opt=adam_init(nets["log_alpha"]), policy_opt=adam_init(nets["policy"]),
                   qfs_opt=adam_init(nets["qfs"]), q_ood_uncertainty_reg=cfg.q_ood_uncertainty_reg)


def rorl_batch(batch: Batch) -> dict[str, jax.Array]:
    """A raorl batch as RORL's trainer receives it: rewards and terminals (B, 1)."""
    return {"observations": batch.observations, "next_observations": batch.next_observations,
            "actions": batch.actions, "rewards": batch.rewards[:, None], "terminals": batch.dones[:, None]}


COMPARED_CONFIG = {"hidden_dims": (16, 16), "batch_size": 8, "num_critics": 3, "num_samples": 4,
                   "policy_smooth_eps": 0.05, "q_smooth_eps": 0.05, "q_ood_eps": 0.05, "policy_smooth_reg": 0.5,
                   "q_smooth_reg": 0.5, "q_ood_reg": 0.5, "q_ood_uncertainty_reg": 3.0,
                   "q_ood_uncertainty_decay": 0.1}
"""docs/rorl.md's comparison: tiny shapes, every term weighted so it moves the parameters."""
UPDATES = 3
# compiled, as training runs them: eagerly, each of their hundreds of small ops would compile on its own
RAORL_INIT = jax.jit(fresh_state, static_argnums=(0, 1))
RAORL_UPDATE = jax.jit(rorl.update, static_argnums=2)

LOSS_ROWS = {"actor_loss": "actor loss (SAC part), relative", "alpha_loss": "alpha loss, relative",
             "critic_loss": "critic TD loss, relative", "q_smooth_loss": "Q-smoothing loss, relative",
             "q_ood_loss": "OOD loss, relative"}
"""raorl's metric -> the table's row, for the losses compared relatively."""
POLICY_SMOOTH_ROW = "policy-smoothing loss, absolute"
"""The policy-smoothing loss is compared absolutely: at ~1e-9 it is the difference of O(1) terms of the KL."""
PARAM_ROWS = {"policy": "actor parameters, largest absolute difference", "qfs": "critic parameters",
              "target_qfs": "target critic parameters", "log_alpha": "log alpha"}
"""The trainer's field -> the table's row (largest absolute difference over every parameter and update)."""
ROWS = (LOSS_ROWS["actor_loss"], POLICY_SMOOTH_ROW, LOSS_ROWS["alpha_loss"], LOSS_ROWS["critic_loss"],
        LOSS_ROWS["q_smooth_loss"], LOSS_ROWS["q_ood_loss"], *PARAM_ROWS.values())
"""The table's rows in docs/rorl.md's order: the actor's terms, alpha's, the critics', then the parameters."""


@dataclass(frozen=True)
class Comparison:
    """The largest differences between raorl's and the port's updates over :data:`UPDATES` updates, by row."""

    differences: dict[str, float]
    """Row (:data:`ROWS`, in that order) -> largest difference."""
    policy_smooth_loss: float
    """The largest policy-smoothing loss of the run (the scale of its absolute difference)."""


def _relative(value: float, reference: float) -> float:
    """|value - reference| / |reference|, 0 where they are equal (the alpha loss is 0 at log alpha = 0)."""
    return 0.0 if value == reference else abs(value - reference) / abs(reference)


def _max_abs(a: Any, b: Any) -> float:
    """The largest absolute difference over every parameter of two networks of one layout."""
    return max(float(np.max(np.abs(np.asarray(x) - np.asarray(y)))) for x, y in zip(jax.tree.leaves(a),
                                                                                   jax.tree.leaves(b)))


def _float64(tree: Any) -> Any:
    """Every floating leaf in float64, as numpy (flax creates float32 parameters even under jax_enable_x64)."""
    return jax.tree.map(lambda x: np.asarray(x, np.float64 if jnp.issubdtype(x.dtype, jnp.floating) else None), tree)


def compare(exact_log_prob: bool = True, q_smooth_pairing: Literal["tiled", "same_state"] = "tiled") -> Comparison:
    """Run raorl's RORL update and the port (RORL's own code, always its tiled pairing) for :data:`UPDATES` updates
    from raorl's initial parameters (its float32 init, then float64), the same batches and the same draws, in
    float64 (jax_enable_x64 scoped to this call)."""
    cfg = tiny_config("rorl", adversary=False, q_smooth_pairing=q_smooth_pairing, **COMPARED_CONFIG)
    init = RAORL_INIT("rorl", cfg)
    with jax.enable_x64(True):
        raorl_state = _float64(init)
        batches = [_float64(b) for b in random_batches(UPDATES, size=cfg.batch_size)]
        settings = settings_from(cfg, raorl_state.act_dim, exact_log_prob)
        trainer, key = trainer_from_raorl(raorl_state, cfg), raorl_state.key
        diffs, smooth_scale = dict.fromkeys(ROWS, 0.0), 0.0
        for batch in batches:
            raorl_state, m = RAORL_UPDATE(raorl_state, batch, cfg)
            draws, key = raorl_draws(key, cfg.batch_size, batch.observations.shape[1], raorl_state.act_dim,
                                     cfg.num_samples)
            trainer, losses = train_from_torch(trainer, rorl_batch(batch), draws, settings)
            for name, row in LOSS_ROWS.items():
                diffs[row] = max(diffs[row], _relative(float(m[name]), float(losses[name])))
            smooth = float(losses["policy_smooth_loss"])
            diffs[POLICY_SMOOTH_ROW] = max(diffs[POLICY_SMOOTH_ROW], abs(float(m["policy_smooth_loss"]) - smooth))
            smooth_scale = max(smooth_scale, abs(smooth))
            for field, theirs in networks_from_raorl(raorl_state).items():
                diffs[PARAM_ROWS[field]] = max(diffs[PARAM_ROWS[field]], _max_abs(theirs, getattr(trainer, field)))
    return Comparison(diffs, smooth_scale)
