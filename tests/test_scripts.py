"""The diagnosis scripts' own measurements (scripts/ is not a package: loaded from its file)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("gamma", [0.99, 0.5])
def test_forward_distance_discounted_return_and_distance(gamma: float) -> None:
    attack_episodes = _load("attack_episodes")
    env = attack_episodes.ForwardDistance(gym.make("Hopper-v5"), gamma)
    reference = gym.make("Hopper-v5")
    env.reset(seed=3)
    reference.reset(seed=3)
    x0 = float(reference.unwrapped.data.qpos[0])
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(40):
        action = rng.uniform(-1, 1, size=3)
        _, r, term, trunc, _ = env.step(action)
        _, r_ref, *_ = reference.step(action)
        assert r == r_ref
        rewards.append(r)
        if term or trunc:
            break
    expected = sum(gamma**t * r for t, r in enumerate(rewards))
    assert env.discounted == pytest.approx(expected, rel=1e-12)
    assert env.distance == pytest.approx(float(reference.unwrapped.data.qpos[0]) - x0)
    assert env.distance != 0.0
    # a reset starts both measurements again
    env.reset(seed=4)
    assert env.discounted == 0.0 and env.distance == 0.0
