"""Robustness scored from a dataset alone, without a simulator: what a user on machine B can compute to choose
eps (docs/radius_study.md).

On states ``s`` of the dataset, the min-Q attack of :mod:`raorl.robustness.attacks` (the one the simulator
evaluation runs: first-order, ``s~`` in the L-inf ball of eps x the state std) gives two scores per radius:

* the critic's own value drop ``Q(s, pi(s)) - Q(s, pi(s~))``: how much value the agent believes it loses by
  acting on the attacked observation (also relative to the mean |Q(s, pi(s))|);
* the action change ``||pi(s~) - pi(s)||_2``: how far the attacked observation moves the action.

A smaller drop or change is meant to predict a policy that degrades less under the attack in the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from raorl.robustness.agents import Agent
from raorl.robustness.attacks import AttackConfig, perturb_observations

OFFLINE_FILE = "offline_robustness.jsonl"
"""Written into each run directory by ``raorl offline-robustness``: one row per seed and radius."""
CHUNK = 1024
"""States attacked per jitted call; the last chunk is padded so every call has one shape."""


@dataclass(frozen=True)
class OfflineScore:
    """One agent's offline robustness at one attack radius, averaged over the dataset states scored."""

    run_dir: str
    seed: int
    eps: float
    """Attack radius, x the dataset's state std per dimension."""
    value_drop: float
    """Mean of Q(s, pi(s)) - Q(s, pi(s~)) (min over the critic ensemble, as the attack reads it)."""
    value_drop_rel: float
    """value_drop / mean |Q(s, pi(s))|."""
    action_change: float
    """Mean of ||pi(s~) - pi(s)||_2."""
    states: int
    """Number of dataset states averaged over."""


def _attacked(agent: Agent, states: np.ndarray, radius: jax.Array, cfg: AttackConfig,
              key: jax.Array) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Q(s, pi(s)), Q(s, pi(s~)), ||pi(s~) - pi(s)||) for every state, attacked in padded chunks."""
    n = len(states)
    pad = -n % CHUNK
    padded = np.concatenate([states, np.repeat(states[:1], pad, axis=0)]).astype(np.float32)
    q_clean, q_attacked, change = [], [], []
    for i in range(0, len(padded), CHUNK):
        obs = jnp.asarray(padded[i:i + CHUNK])
        keys = jax.random.split(jax.random.fold_in(key, i), CHUNK)
        adv = perturb_observations(keys, obs, radius, agent.act, agent.q, cfg)
        a, a_adv = agent.act(obs), agent.act(adv)
        q_clean.append(np.asarray(agent.q(obs, a)))
        q_attacked.append(np.asarray(agent.q(obs, a_adv)))
        change.append(np.asarray(jnp.linalg.norm(a_adv - a, axis=-1)))
    return tuple(np.concatenate(v)[:n].astype(np.float64) for v in (q_clean, q_attacked, change))  # type: ignore


def offline_scores(agent: Agent, states: np.ndarray, eps: tuple[float, ...], attack_steps: int = 10,
                   seed: int = 0) -> list[OfflineScore]:
    """The offline scores of ``agent`` on raw dataset ``states`` (N, obs_dim) at every radius of ``eps``.

    Refused, naming the run and the field, when the run kept no critic or the states do not fit the agent.
    """
    if agent.q is None:
        raise ValueError(f"{agent.run_dir}: field critic: the offline score needs the run's critic, but its agent "
                         f"files hold only the actor (trained with save_critic=False)")
    states = np.asarray(states, np.float32)
    obs_std = np.asarray(agent.obs_std, np.float32)
    if states.ndim != 2 or states.shape[1] != obs_std.shape[0] or len(states) == 0:
        raise ValueError(f"{agent.run_dir}: field obs_dim: the run has {obs_std.shape[0]} but the states are "
                         f"{states.shape}")
    cfg = AttackConfig(kind="min_q", order="first", steps=attack_steps)
    out = []
    for e in eps:
        if not e >= 0:
            raise ValueError(f"eps {e}: attack radii must be >= 0")
        q_clean, q_att, change = _attacked(agent, states, jnp.asarray(np.float32(e) * obs_std), cfg,
                                           jax.random.key(seed))
        drop = float(np.mean(q_clean - q_att))
        out.append(OfflineScore(run_dir=agent.run_dir, seed=agent.seed, eps=float(e), value_drop=drop,
                                value_drop_rel=drop / max(float(np.mean(np.abs(q_clean))), 1e-12),
                                action_change=float(np.mean(change)), states=len(states)))
    return out


def sample_states(observations: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    """``n`` dataset states drawn without replacement (all of them when the dataset has fewer)."""
    rng = np.random.default_rng(seed)
    rows = np.sort(rng.choice(len(observations), size=min(n, len(observations)), replace=False))
    return np.asarray(observations[rows], np.float32)
