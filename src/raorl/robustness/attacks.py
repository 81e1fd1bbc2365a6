"""Observation attacks: the agent sees an ``s~`` in the L-inf ball ``|s~ - s| <= eps * std`` (RORL's protocol).

``random`` draws ``s~`` uniformly; ``min_q`` minimises the agent's own critic ``Q(s, pi(s~))`` and
``action_diff`` maximises ``||pi(s~) - pi(s)||^2``, either by projected signed-gradient steps
(:func:`raorl.signed_gradient.signed_descent`, the routine the training adversary uses) or by the
best of random samples. See :mod:`raorl.robustness` for the protocol.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from raorl.robustness.agents import Agent
from raorl.robustness_grid import DEFAULT_ATTACK_STEPS, Attack, AttackOrder
from raorl.signed_gradient import signed_descent
from raorl.validation import RULES, AtLeastOne, check_fields

ZERO_ORDER_SAMPLES = 50
"""Random candidates of a zero-order attack (RORL's ``num_samples``); the clean state is added."""


@dataclass(frozen=True)
class AttackConfig:
    """How observations are attacked; hashable, so it is a static argument of the jitted attack."""

    __pydantic_config__ = RULES

    kind: Attack
    """random, min_q or action_diff."""
    order: AttackOrder = "first"
    """first: signed-gradient steps (PGD); zero: best of random samples (ignored by random)."""
    steps: AtLeastOne = DEFAULT_ATTACK_STEPS
    """Gradient steps of a first-order attack, each of size eps * std / steps."""
    samples: AtLeastOne = ZERO_ORDER_SAMPLES
    """Random candidates of a zero-order attack (the clean state is always a candidate too)."""

    def __post_init__(self) -> None:
        check_fields(self)


def _uniform(keys: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """One U(-1, 1) draw of ``shape`` per key: (B,) keys -> (B, *shape)."""
    # drawn flat and reshaped: XLA:CPU takes seconds to compile threefry for a multi-dim shape
    size = math.prod(shape)
    return jax.vmap(lambda k: jax.random.uniform(k, (size,), minval=-1.0, maxval=1.0).reshape(shape))(keys)


def _objective(
    kind: str, act: Callable[[jax.Array], jax.Array], q: Callable[[jax.Array, jax.Array], jax.Array]
) -> Callable[[jax.Array, jax.Array], jax.Array]:
    """(true obs, perturbed obs) -> (B,) value the attacker minimises."""
    if kind == "min_q":
        return lambda obs, adv: q(obs, act(adv))
    return lambda obs, adv: -jnp.sum((act(adv) - act(obs)) ** 2, axis=-1)


def _first_order(
    keys: jax.Array, obs: jax.Array, radius: jax.Array, objective: Callable[[jax.Array, jax.Array], jax.Array],
    cfg: AttackConfig,
) -> jax.Array:
    """PGD: ``cfg.steps`` steps ``s~ <- proj(s~ - eps/k * sign(grad objective))``."""
    start = obs if cfg.kind == "min_q" else obs + radius * _uniform(keys, obs.shape[-1:])
    # rows are independent (act and q act row-wise), so the gradient of the sum is per-row
    grad = jax.grad(lambda adv: jnp.sum(objective(obs, adv)))
    return signed_descent(grad, start, obs - radius, obs + radius, radius / cfg.steps, cfg.steps)


def _zero_order(
    keys: jax.Array, obs: jax.Array, radius: jax.Array, objective: Callable[[jax.Array, jax.Array], jax.Array],
    cfg: AttackConfig,
) -> jax.Array:
    """Best of the clean state and ``cfg.samples`` uniform points of the ball (RORL's zero order)."""
    batch, dim = obs.shape
    deltas = jnp.concatenate([jnp.zeros((batch, 1, dim), obs.dtype), radius * _uniform(keys, (cfg.samples, dim))], 1)
    candidates = obs[:, None, :] + deltas
    n = cfg.samples + 1
    values = objective(jnp.repeat(obs, n, axis=0), candidates.reshape(batch * n, dim)).reshape(batch, n)
    # the clean state is candidate 0, so ties (e.g. eps = 0) keep it
    best = jnp.argmin(values, axis=1)
    return jnp.take_along_axis(candidates, best[:, None, None], axis=1)[:, 0]


@partial(jax.jit, static_argnames=("act", "q", "cfg"))
def perturb_observations(
    keys: jax.Array,
    obs: jax.Array,
    radius: jax.Array,
    act: Callable[[jax.Array], jax.Array],
    q: Callable[[jax.Array, jax.Array], jax.Array],
    cfg: AttackConfig,
) -> jax.Array:
    """Attacked observations ``s~`` with ``|s~ - s| <= radius`` per dimension (RORL's attacks).

    ``keys``: (B,) PRNG keys, one per row; ``obs``: (B, obs_dim) raw observations; ``radius``:
    (obs_dim,) = eps * state std. ``act`` and ``q`` are static (hashed by identity), so one agent
    compiles once per batch shape and every eps reuses the compilation.
    """
    if cfg.kind == "random":
        adv = obs + radius * _uniform(keys, obs.shape[-1:])
    elif cfg.order == "first":
        adv = _first_order(keys, obs, radius, _objective(cfg.kind, act, q), cfg)
    else:
        adv = _zero_order(keys, obs, radius, _objective(cfg.kind, act, q), cfg)
    return jnp.clip(adv, obs - radius, obs + radius)


@jax.jit
def step_keys(key: jax.Array, episode_ids: jax.Array, t: jax.Array) -> jax.Array:
    """The attack key of each episode at time step ``t``: ``fold_in(fold_in(key, episode), t)``."""
    return jax.vmap(lambda i: jax.random.fold_in(jax.random.fold_in(key, i), t))(episode_ids)


class ObservationAttack:
    """The ``obs_transform`` of :func:`raorl.evaluation.run_episodes` that attacks every observation.

    ``run_episodes`` calls it once per lock-step step and all episodes start together, so the call
    count is the time step of every episode still running. Batches are padded to ``n_episodes``
    rows so the jitted attack sees one shape however many episodes are still running.
    """

    def __init__(self, agent: Agent, cfg: AttackConfig, eps: float, n_episodes: int, seed: int) -> None:
        obs_std = np.asarray(agent.obs_std, dtype=np.float32)
        if obs_std.ndim != 1 or not np.all(np.isfinite(obs_std)) or np.any(obs_std < 0):
            raise ValueError(f"{agent.run_dir}: field obs_std must be a finite non-negative (obs_dim,) vector")
        if cfg.kind == "min_q" and agent.q is None:
            raise ValueError(f"{agent.run_dir}: the min_q attack needs the agent's critic, but the run's agent files "
                             f"hold only the actor (trained with save_critic=False)")
        self._agent = agent
        self._cfg = cfg
        self._radius = jnp.asarray(np.float32(eps) * obs_std)
        self._n = n_episodes
        self._key = jax.random.key(seed)
        self._t = 0

    def __call__(self, obs: np.ndarray, episode_ids: np.ndarray) -> np.ndarray:
        rows, dim = obs.shape
        if dim != self._radius.shape[0]:
            raise ValueError(
                f"{self._agent.run_dir}: field obs_std has {self._radius.shape[0]} dims but "
                f"{self._agent.env_id} observations have {dim}"
            )
        pad = self._n - rows
        padded = np.concatenate([obs, np.repeat(obs[:1], pad, axis=0)]).astype(np.float32)
        ids = np.concatenate([episode_ids, np.repeat(episode_ids[:1], pad)]).astype(np.int32)
        keys = step_keys(self._key, jnp.asarray(ids), jnp.int32(self._t))
        adv = perturb_observations(keys, jnp.asarray(padded), self._radius, self._agent.act, self._agent.q, self._cfg)
        self._t += 1
        return np.asarray(adv)[:rows]
