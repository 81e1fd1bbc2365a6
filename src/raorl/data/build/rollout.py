"""Rolling a stochastic SAC actor out in lock-step environments, each episode a function of (seed, stream, index)."""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from raorl.data.behaviour import sac_act
from raorl.evaluation import make_env

MAX_LANES = 32
"""Most environments stepped in lock-step. The actor always sees a batch of this many rows (idle
ones padded): a matmul's rounding can depend on the batch shape, never on the other rows."""


@dataclass(frozen=True, eq=False)
class Episode:
    """One recorded episode; ``observations`` has one row more than ``actions`` (the final state)."""

    index: int
    seed: int
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool
    truncated: bool

    def __len__(self) -> int:
        return len(self.rewards)

    def cut(self, length: int) -> Episode:
        """The first ``length`` steps, ending truncated (the step budget ran out)."""
        return Episode(
            self.index, self.seed, self.observations[: length + 1], self.actions[:length],
            self.rewards[:length], terminated=False, truncated=True,
        )


@partial(jax.jit, static_argnames=("act_dim", "hidden_dims"))
def sample_actions(
    params: Any, obs: jax.Array, stream_key: jax.Array, episodes: jax.Array, steps: jax.Array,
    act_dim: int, hidden_dims: tuple[int, ...],
) -> jax.Array:
    """SAC's stochastic action per row, with noise keyed by (stream, episode, step) alone."""
    keys = jax.vmap(lambda e, t: jax.random.fold_in(jax.random.fold_in(stream_key, e), t))(episodes, steps)
    act = partial(sac_act, act_dim=act_dim, hidden_dims=hidden_dims, deterministic=False)
    return jax.vmap(act, in_axes=(None, 0, 0))(params, obs, keys)


@jax.jit
def add_noise(actions: jax.Array, noise_key: jax.Array, episodes: jax.Array, steps: jax.Array,
              scale: jax.Array) -> jax.Array:
    """``actions`` + N(0, scale^2) per dimension, keyed by (episode, step) alone, clipped to [-1, 1]."""
    keys = jax.vmap(lambda e, t: jax.random.fold_in(jax.random.fold_in(noise_key, e), t))(episodes, steps)
    noise = jax.vmap(lambda k, a: jax.random.normal(k, a.shape, a.dtype))(keys, actions)
    return jnp.clip(actions + scale * noise, -1.0, 1.0)


def stream_tag(label: str) -> int:
    """The 31-bit integer that names random stream ``label`` (for ``jax.random.fold_in`` and seed sequences)."""
    # fold_in takes a 32-bit integer; crc32 is stable across processes (unlike hash())
    return zlib.crc32(label.encode()) & 0x7FFFFFFF


def _reset_seed(seed: int, tag: int, episode: int) -> int:
    return int(np.random.SeedSequence([seed, tag, episode]).generate_state(1)[0])


def rollout(
    env_id: str, params: Any, act_dim: int, hidden_dims: tuple[int, ...], steps: int, seed: int, label: str,
    bar: tqdm | None = None, action_noise: float = 0.0,
) -> list[Episode]:
    """Episodes 0, 1, ... of the stream ``label`` until ``steps`` transitions; the last one is cut to fit.
    ``action_noise`` > 0 adds N(0, action_noise^2) to every sampled action (clipped to [-1, 1]), keyed like the
    actor's own noise; the recorded action is the one the environment received.

    Episodes run in lock-step on up to :data:`MAX_LANES` environments. A running episode is
    stopped as soon as it surely reaches past the budget: the episodes before it have at least
    their current lengths, so its start is at least their sum.
    """
    tag = stream_tag(label)
    stream_key = jax.random.fold_in(jax.random.PRNGKey(seed), tag)
    noise_key = jax.random.fold_in(stream_key, stream_tag("action noise"))
    params = jax.tree_util.tree_map(jnp.asarray, params)
    envs = [make_env(env_id) for _ in range(min(MAX_LANES, math.ceil(steps / 1000)))]
    n_lanes = len(envs)
    max_len = envs[0].spec.max_episode_steps or steps
    obs_dim = envs[0].observation_space.shape[0]
    obs_buf = np.zeros((n_lanes, max_len + 1, obs_dim), np.float32)
    act_buf = np.zeros((n_lanes, max_len, act_dim), np.float32)
    rew_buf = np.zeros((n_lanes, max_len), np.float32)
    lane_ep = np.full(n_lanes, -1, np.int64)
    lane_len = np.zeros(n_lanes, np.int64)
    batch_obs = np.zeros((MAX_LANES, obs_dim), np.float32)
    batch_ep = np.zeros(MAX_LANES, np.uint32)
    batch_t = np.zeros(MAX_LANES, np.uint32)
    lengths: list[int] = []  # current length of every launched episode, by index
    seeds: list[int] = []
    finished: list[Episode] = []
    total = 0  # sum of lengths: a lower bound on where the next episode would start
    lowest, below_lowest = 0, 0  # lowest running episode index, total length of those before it

    def launch(lane: int) -> None:
        i = len(lengths)
        seeds.append(_reset_seed(seed, tag, i))
        lengths.append(0)
        obs_buf[lane, 0] = envs[lane].reset(seed=seeds[i])[0]
        lane_ep[lane], lane_len[lane] = i, 0

    def finish(lane: int, terminated: bool, truncated: bool) -> None:
        i, n = int(lane_ep[lane]), int(lane_len[lane])
        finished.append(Episode(i, seeds[i], obs_buf[lane, : n + 1].copy(), act_buf[lane, :n].copy(),
                                rew_buf[lane, :n].copy(), terminated, truncated))
        lane_ep[lane] = -1

    for lane in range(n_lanes):
        launch(lane)
    while (lane_ep >= 0).any():
        active = np.flatnonzero(lane_ep >= 0)
        batch_obs[:n_lanes] = obs_buf[np.arange(n_lanes), lane_len]
        batch_ep[:n_lanes], batch_t[:n_lanes] = np.maximum(lane_ep, 0), lane_len
        actions = sample_actions(params, batch_obs, stream_key, batch_ep, batch_t, act_dim, hidden_dims)
        if action_noise > 0:
            actions = add_noise(actions, noise_key, batch_ep, batch_t, jnp.float32(action_noise))
        actions = np.asarray(actions)
        for lane in active:
            t = lane_len[lane]
            obs, rew, term, trunc, _ = envs[lane].step(actions[lane])
            act_buf[lane, t], rew_buf[lane, t], obs_buf[lane, t + 1] = actions[lane], rew, obs
            lane_len[lane] += 1
            lengths[lane_ep[lane]] += 1
            total += 1
            if term or trunc:
                finish(lane, bool(term), bool(trunc))
        if bar is not None:
            bar.update(min(len(active), bar.total - bar.n))
        running = np.flatnonzero(lane_ep >= 0)
        new_lowest = int(lane_ep[running].min()) if running.size else len(lengths)
        below_lowest += sum(lengths[lowest:new_lowest])
        lowest = new_lowest
        start_bound = below_lowest + np.concatenate([[0], np.cumsum(lengths[lowest:])])
        for lane in running:
            i = lane_ep[lane]
            if start_bound[i - lowest] + lengths[i] >= steps:
                finish(lane, terminated=False, truncated=True)
        for lane in np.flatnonzero(lane_ep < 0):
            if total < steps:
                launch(lane)
    for env in envs:
        env.close()

    episodes, kept = [], 0
    for ep in sorted(finished, key=lambda e: e.index):
        if kept >= steps:
            break
        if len(ep) > steps - kept:
            ep = ep.cut(steps - kept)
        episodes.append(ep)
        kept += len(ep)
    assert kept == steps, (kept, steps)
    return episodes
