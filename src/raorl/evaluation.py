"""Rolling a policy in a Gymnasium task and D4RL-normalised scores.

Episodes run in lock-step: all still-running environments are stepped together so the policy is
called once per time step on a batch, which is what makes a jitted JAX policy cheap to evaluate.
Each episode ``i`` is seeded with ``seed + i``, so every return is reproducible on its own.

Importing this module registers raorl's own task ids (``raorl/antmaze-*``, ``raorl/pen-v1``, ...;
raorl.envs); :func:`make_env` is where the package builds every environment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import raorl.envs  # noqa: F401  (registers the raorl/... task ids)

Policy = Callable[[np.ndarray], np.ndarray]
"""Maps a batch of raw observations (n, obs_dim) to a batch of actions (n, act_dim)."""

ObsTransform = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""(observations, episode indices) -> observations the policy sees (used by observation attacks)."""

StepObserver = Callable[[int, np.ndarray, dict[str, Any]], None]
"""(episode index, observation, info) after each reset and each step: to record the episodes' trajectories."""


@dataclass(frozen=True)
class EpisodeStats:
    returns: np.ndarray
    lengths: np.ndarray

    @property
    def mean(self) -> float:
        return float(self.returns.mean())

    @property
    def std(self) -> float:
        return float(self.returns.std())


MUJOCO_NOTICES_DROPPED = ("compiler attribute 'settotalmass' is deprecated",)
"""MuJoCo warnings about Gymnasium's own model files, which no user can act on (HalfCheetah's
half_cheetah.xml sets ``settotalmass``): printed twice per environment, hundreds of times per
robustness sweep, they would bury everything else a run prints."""


def make_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gym.make``, with MuJoCo's :data:`MUJOCO_NOTICES_DROPPED` silenced while the model compiles; any other
    MuJoCo warning is printed as MuJoCo prints it, and MuJoCo's own handler is back afterwards."""
    previous = mujoco.get_mju_user_warning()

    def warn(message: str) -> None:
        if message.startswith(MUJOCO_NOTICES_DROPPED):
            return
        if previous is not None:
            previous(message)
        else:
            print(f"WARNING: {message}\n", flush=True)

    mujoco.set_mju_user_warning(warn)
    try:
        return gym.make(env_id, **kwargs)
    finally:
        mujoco.set_mju_user_warning(previous)


def run_episodes(
    make: Callable[[], gym.Env],
    policy: Policy,
    n_episodes: int,
    seed: int,
    obs_transform: ObsTransform | None = None,
    observe: StepObserver | None = None,
) -> EpisodeStats:
    """Run ``n_episodes`` full episodes (until termination or the time limit), episode ``i`` reset with seed
    ``seed + i``, and return their stats; ``observe`` sees every observation the environments return."""
    envs = [make() for _ in range(n_episodes)]
    first = []
    for i, env in enumerate(envs):
        o, info = env.reset(seed=seed + i)
        if observe is not None:
            observe(i, o, info)
        first.append(o)
    obs = np.stack(first).astype(np.float32)
    returns = np.zeros(n_episodes, dtype=np.float64)
    lengths = np.zeros(n_episodes, dtype=np.int64)
    active = np.arange(n_episodes)
    while active.size:
        seen = obs[active] if obs_transform is None else obs_transform(obs[active], active)
        actions = np.asarray(policy(np.asarray(seen, dtype=np.float32)))
        still = []
        for j, i in enumerate(active):
            o, r, term, trunc, info = envs[i].step(actions[j])
            if observe is not None:
                observe(int(i), o, info)
            returns[i] += r
            lengths[i] += 1
            obs[i] = o
            if not (term or trunc):
                still.append(i)
        active = np.asarray(still, dtype=np.int64)
    for env in envs:
        env.close()
    return EpisodeStats(returns=returns, lengths=lengths)


def normalized_score(returns: np.ndarray | float, ref_min: float, ref_max: float) -> np.ndarray:
    """D4RL's normalised score 100 * (R - R_random) / (R_expert - R_random) (Fu et al., 2020)."""
    return 100.0 * (np.asarray(returns, dtype=np.float64) - ref_min) / (ref_max - ref_min)
