"""raorl.envs.adroit: D4RL's v1 hand tasks, with D4RL's episode lengths, pen's end and D4RL's dense rewards."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import gymnasium_robotics
import numpy as np
import pytest

from raorl.data.registry import adroit_env_id
from raorl.env_ids import adroit_task
from raorl.envs.adroit import goal_reached, pen_goal_achieved

SIZES = {"pen": (45, 24, 100), "door": (39, 28, 200), "hammer": (46, 26, 200), "relocate": (39, 30, 200)}


def d4rl_door_reward(env) -> float:
    """D4RL's door_v0.py reward, from the simulator state."""
    data = env.data
    handle, palm = data.site_xpos[env.handle_site_id], data.site_xpos[env.grasp_site_id]
    door = data.qpos[env.door_hinge_addrs]
    reward = -0.1 * np.linalg.norm(palm - handle) - 0.1 * (door - 1.57) ** 2 - 1e-5 * np.sum(data.qvel**2)
    return float(reward + 2 * (door > 0.2) + 8 * (door > 1.0) + 10 * (door > 1.35))


def d4rl_relocate_reward(env) -> float:
    """D4RL's relocate_v0.py reward, from the simulator state."""
    data = env.data
    obj, palm, target = data.xpos[env.obj_body_id], data.site_xpos[env.S_grasp_site_id], data.site_xpos[env.target_obj_site_id]
    reward = -0.1 * np.linalg.norm(palm - obj)
    if obj[2] > 0.04:
        reward += 1.0 - 0.5 * np.linalg.norm(palm - target) - 0.5 * np.linalg.norm(obj - target)
    distance = np.linalg.norm(obj - target)
    return float(reward + 10.0 * (distance < 0.1) + 20.0 * (distance < 0.05))


@pytest.mark.parametrize("task", sorted(SIZES))
def test_sizes_and_episode_length(task: str) -> None:
    env = gym.make(adroit_env_id(task))
    obs_dim, act_dim, steps = SIZES[task]
    assert env.observation_space.shape == (obs_dim,) and env.action_space.shape == (act_dim,)
    assert env.spec.max_episode_steps == steps
    assert env.reset(seed=0)[0].shape == (obs_dim,)


@pytest.mark.parametrize(("task", "reference"), [("door", d4rl_door_reward), ("relocate", d4rl_relocate_reward)])
def test_dense_reward_is_d4rls(task: str, reference) -> None:
    env = gym.make(adroit_env_id(task))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        _, reward, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert reward == pytest.approx(reference(env.unwrapped), abs=1e-9)


def test_hammer_hand_term_has_d4rls_sign() -> None:
    gym.register_envs(gymnasium_robotics)
    wrapped, plain = gym.make(adroit_env_id("hammer")), gym.make("AdroitHandHammer-v1")
    wrapped.reset(seed=0)
    plain.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        action = rng.uniform(-1, 1, 26)
        _, ours, *_ = wrapped.step(action)
        _, theirs, *_ = plain.step(action)
        inner = wrapped.unwrapped
        palm, hammer = inner.data.site_xpos[inner.S_grasp_site_id], inner.data.xpos[inner.obj_body_id]
        assert ours == pytest.approx(theirs - 0.2 * np.linalg.norm(palm - hammer), abs=1e-9)


def random_pen_steps(episodes: int, scale: float, seed: int) -> Iterator[tuple[Any, int, np.ndarray, bool, bool, dict]]:
    """(env, step, observation, terminated, truncated, info) of every step of ``episodes`` pen episodes under
    uniform random actions in [-scale, scale]."""
    env = gym.make(adroit_env_id("pen"))
    rng = np.random.default_rng(seed)
    for episode in range(episodes):
        env.reset(seed=episode)
        for step in range(1, 101):
            obs, _, terminated, truncated, info = env.step(rng.uniform(-scale, scale, 24))
            yield env, step, obs, terminated, truncated, info
            if terminated or truncated:
                break


def test_pen_ends_when_dropped_and_after_100_steps() -> None:
    ends = []
    for env, step, _, terminated, truncated, _ in random_pen_steps(3, 1.0, seed=0):
        if terminated:
            assert env.unwrapped.data.xpos[env.unwrapped.obj_body_id][2] < 0.075
        if terminated or truncated:
            ends.append((step, terminated))
    assert all(step <= 100 for step, _ in ends) and any(terminated for _, terminated in ends)


def test_goal_reached_is_d4rls_success_rule() -> None:
    # D4RL's evaluate_success: pen counts an episode whose goal held on more than 20 steps, the others 25
    assert goal_reached("pen", np.array([0, 20, 21, 100])).tolist() == [False, False, True, True]
    assert goal_reached("door", np.array([25, 26])).tolist() == [False, True]
    assert adroit_task(adroit_env_id("pen")) == "pen" and adroit_task("Hopper-v5") is None


def test_pen_goal_achieved_from_the_observation_is_the_tasks_success() -> None:
    seen = [(bool(pen_goal_achieved(obs)), bool(info["success"])) for _, _, obs, _, _, info in random_pen_steps(4, 0.3, 1)]
    assert all(ours == theirs for ours, theirs in seen) and len(seen) > 50
    assert pen_goal_achieved(np.concatenate([np.zeros(33), [0, 0, 1], [0, 0, 1], [0.01, 0, 0], np.zeros(3)])) \
        and not pen_goal_achieved(np.concatenate([np.zeros(33), [0, 0, 1], [0, 0, 1], [0.1, 0, 0], np.zeros(3)]))
