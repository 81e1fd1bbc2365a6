"""A tiny goal-reaching behaviour folder (200 steps of SAC), shared by the build and selection tests."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from raorl.data.behaviour import BUFFER_FILE, SACConfig, train_behaviour

TINY = SACConfig(task="antmaze", total_steps=200, warmup_steps=100, update_every=50, checkpoint_every=100,
                 eval_episodes=1, state_every=100, hidden_dims=(32, 32), batch_size=32)


@pytest.fixture(scope="session")
def tiny_sac() -> SACConfig:
    """The tiny SAC run's settings, for tests that train it on."""
    return TINY


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(behaviour folder, state folder) of 200 steps of SAC, in two runs (the second resumes, on another
    machine: without the replay buffer)."""
    folder, state = tmp_path_factory.mktemp("antmaze_assets"), tmp_path_factory.mktemp("antmaze_state")
    cfg = dataclasses.replace(TINY, state_dir=state)
    train_behaviour(dataclasses.replace(cfg, total_steps=100), asset_dir=folder, log=lambda *_: None)
    (state / BUFFER_FILE).unlink()
    train_behaviour(cfg, asset_dir=folder, log=lambda *_: None)
    return folder, state


@pytest.fixture(scope="module")
def assets(trained: tuple[Path, Path]) -> Path:
    """The behaviour folder of :func:`trained`."""
    return trained[0]
