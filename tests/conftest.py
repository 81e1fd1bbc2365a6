"""Fixtures shared across the suite: small datasets written by the tests themselves, and one XLA compilation cache."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import gymnasium as gym
import h5py
import jax
import numpy as np
import pytest

COMPILATION_CACHE_ENV = {
    "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0",
    "JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES": "0",
}
"""With the cache directory, what makes JAX keep every compiled program (by default only those over a second)."""
CACHE_DIR = pytest.StashKey[str]()
"""Where this run's cache lives (removed at the end of the run)."""


def pytest_configure(config: pytest.Config) -> None:
    """A persistent XLA compilation cache shared by every test and the CLI subprocesses they start, fresh per run.

    Many tests compile the same small programs (an algorithm's init, a tiny train chunk) again in a new jit or a new
    process; with the cache each compiles once per run (the suite's time is mostly compilation). A cached program is
    the one XLA compiled for the same HLO and options on this machine, so results are the same bits. Set before any
    test module computes with JAX, which is when JAX first looks at the cache settings. Under pytest-xdist each
    worker makes its own; the controller, which runs no test, makes none.
    """
    if getattr(config.option, "numprocesses", None) and not hasattr(config, "workerinput"):
        return
    cache = tempfile.mkdtemp(prefix="raorl-tests-xla-cache-")
    config.stash[CACHE_DIR] = cache
    os.environ.update(COMPILATION_CACHE_ENV, JAX_COMPILATION_CACHE_DIR=cache)  # inherited by subprocesses
    jax.config.update("jax_compilation_cache_dir", cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def pytest_unconfigure(config: pytest.Config) -> None:
    shutil.rmtree(config.stash.get(CACHE_DIR, ""), ignore_errors=True)


def write_d4rl_rollouts(path: Path, env_id: str = "Hopper-v5", steps: int = 1500, seed: int = 0,
                        max_episode_steps: int = 200) -> Path:
    """Roll random actions in a real MuJoCo task and write them in D4RL's hdf5 layout."""
    env = gym.make(env_id, max_episode_steps=max_episode_steps)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    rows: dict[str, list] = {k: [] for k in ("observations", "actions", "rewards", "terminals", "timeouts")}
    episode = 0
    for _ in range(steps):
        act = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        nxt, rew, term, trunc, _ = env.step(act)
        rows["observations"].append(obs)
        rows["actions"].append(act)
        rows["rewards"].append(rew)
        rows["terminals"].append(term)
        rows["timeouts"].append(trunc)
        obs = nxt
        if term or trunc:
            episode += 1
            obs, _ = env.reset(seed=seed + episode)
    rows["timeouts"][-1] = True  # the final partial episode is cut, as in D4RL's files
    with h5py.File(path, "w") as f:
        for k, v in rows.items():
            dtype = bool if k in ("terminals", "timeouts") else np.float32
            f.create_dataset(k, data=np.asarray(v, dtype=dtype))
    return path


@pytest.fixture(autouse=True)
def isolated_roots(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Point the Minari root, D4RL's folder and the stats cache into tmp_path: nothing touches ~/."""
    for var, sub in (("MINARI_DATASETS_PATH", "minari"), ("D4RL_DATASET_DIR", "d4rl"), ("RAORL_CACHE_DIR", "cache")):
        (tmp_path / sub).mkdir()
        monkeypatch.setenv(var, str(tmp_path / sub))
    return tmp_path


@pytest.fixture(scope="session")
def hopper_hdf5(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A ~1.5k-transition D4RL-layout file named like a D4RL hopper dataset (so env Hopper-v5)."""
    return write_d4rl_rollouts(tmp_path_factory.mktemp("d4rl") / "hopper-random-tiny.hdf5")
