"""Fixtures that write tiny datasets: D4RL-layout hdf5 files (h5py) and a Minari dataset (DataCollector)."""

from __future__ import annotations

import re
import shutil
import warnings
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path

import h5py
import numpy as np
import pytest

from raorl.data import DatasetError

HOPPER_OBS, HOPPER_ACT = 11, 3
MINARI_ID = "raorl/hopper/unit-v0"

# Episode layout of the hand-made D4RL file: rows 0-4 end in a terminal, rows 5-8 in a timeout,
# rows 9-11 are cut off by the end of the file (no flag at all).
TERMINAL_ROW, TIMEOUT_ROW, N_ROWS = 4, 8, 12


def d4rl_arrays(obs_dim: int = HOPPER_OBS, act_dim: int = HOPPER_ACT) -> dict[str, np.ndarray]:
    """Row-coded arrays: observations[i, j] = i + j / 100, so every shift is visible in the values."""
    rows = np.arange(N_ROWS, dtype=np.float64)
    terminals = np.zeros(N_ROWS, dtype=bool)
    terminals[TERMINAL_ROW] = True
    timeouts = np.zeros(N_ROWS, dtype=bool)
    timeouts[TIMEOUT_ROW] = True
    return {
        "observations": rows[:, None] + np.arange(obs_dim) / 100.0,
        "actions": (-rows[:, None] - np.arange(act_dim) / 100.0).astype(np.float32),
        "rewards": rows * 10.0,
        "terminals": terminals,
        "timeouts": timeouts,
    }


def write_hdf5(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    with h5py.File(path, "w") as f:
        for key, value in arrays.items():
            f.create_dataset(key, data=value)
        f.create_dataset("infos/qpos", data=np.zeros((1, 2)))  # extra D4RL keys must be ignored
        f.create_dataset("metadata/algorithm", data="SAC")
    return path


@pytest.fixture
def raises() -> Callable[..., AbstractContextManager]:
    """``raises(path, field, *words)``: pytest.raises for a DatasetError whose message starts with the
    file (and ``field '<field>': `` when a field is given) and contains every word (regexes)."""

    def expect(path: Path | str, field: str | None, *words: str) -> AbstractContextManager:
        where = re.escape(str(path))
        pattern = f"^{where}: field '{re.escape(field)}': " if field else f"^{where}: "
        return pytest.raises(DatasetError, match=pattern + "".join(f"(?=.*{w})" for w in words))

    return expect


@pytest.fixture
def raw_d4rl() -> dict[str, np.ndarray]:
    """The arrays of the hand-made D4RL file (a fresh copy per test)."""
    return d4rl_arrays()


@pytest.fixture
def write_d4rl(tmp_path: Path) -> Callable[..., Path]:
    """Write a D4RL-layout file; ``name`` decides the family (and so the env check), ``**changes`` edit keys."""

    def write(name: str = "hopper-test.hdf5", drop: tuple[str, ...] = (), **changes: np.ndarray) -> Path:
        arrays = {**d4rl_arrays(), **changes}
        for key in drop:
            del arrays[key]
        return write_hdf5(tmp_path / name, arrays)

    return write


@pytest.fixture(scope="session")
def minari_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real Minari dataset: Hopper-v5, random actions, episodes ending in termination and truncation."""
    import gymnasium as gym
    import minari

    root = tmp_path_factory.mktemp("minari_template")
    with pytest.MonkeyPatch.context() as mp, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Minari nags about missing author/description metadata
        mp.setenv("MINARI_DATASETS_PATH", str(root))
        env = minari.DataCollector(gym.make("Hopper-v5", max_episode_steps=30))
        env.action_space.seed(0)
        for seed in range(4):  # with these seeds: 26 steps terminal, 30 truncated, 20 terminal, 30 truncated
            env.reset(seed=seed)
            while True:
                _, _, terminated, truncated, _ = env.step(env.action_space.sample())
                if terminated or truncated:
                    break
        env.reset(seed=9)
        for _ in range(5):  # left unfinished: Minari closes it as truncated
            env.step(env.action_space.sample())
        env.create_dataset(dataset_id=MINARI_ID, algorithm_name="random", ref_min_score=-1.0, ref_max_score=10.0)
        env.close()
    return root / MINARI_ID


@pytest.fixture
def minari_dataset(minari_template: Path, isolated_roots: Path) -> Path:
    """A private copy of the template dataset inside this test's Minari root."""
    target = isolated_roots / "minari" / MINARI_ID
    shutil.copytree(minari_template, target)
    return target


@pytest.fixture
def minari_id() -> str:
    return MINARI_ID
