"""D4RL's v1 Adroit hand tasks (pen, door, hammer, relocate) on Gymnasium-Robotics' AdroitHand*-v1.

Gymnasium-Robotics ported D4RL's ``hand_manipulation_suite`` (``*_v0.py``, DAPG's tasks):
observations and actions have D4RL's sizes and order (pen 45/24, door 39/28, hammer 46/26,
relocate 39/30) and the dense reward is D4RL's, except in two places this wrapper restores:

* **the hand-to-object term of door, hammer and relocate**: D4RL rewards ``-0.1 * |palm - object|``
  (handle, hammer, ball); Gymnasium-Robotics 1.2.1 to 1.4.2 add ``+0.1 * |palm - object|``
  (Gymnasium-Robotics pull request 220), so ``0.2 * |palm - object|`` is subtracted here;
* **pen's episode**: D4RL's pen lasts 100 steps (``max_episode_steps=100``, Gymnasium-Robotics:
  200) and ends when the pen falls (its height below 0.075 m); Gymnasium-Robotics never ends it.

Door, hammer and relocate last 200 steps in both. Scores are D4RL-normalised with
``registry.REF_SCORES`` (D4RL's ``infos.py``).
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym
import numpy as np

TASKS: dict[str, str] = {
    "pen": "gymnasium_robotics.envs.adroit_hand.adroit_pen:AdroitHandPenEnv",
    "door": "gymnasium_robotics.envs.adroit_hand.adroit_door:AdroitHandDoorEnv",
    "hammer": "gymnasium_robotics.envs.adroit_hand.adroit_hammer:AdroitHandHammerEnv",
    "relocate": "gymnasium_robotics.envs.adroit_hand.adroit_relocate:AdroitHandRelocateEnv",
}
"""Gymnasium-Robotics' class behind each of D4RL's hand tasks."""

EPISODE_STEPS: dict[str, int] = {"pen": 100, "door": 200, "hammer": 200, "relocate": 200}
"""D4RL's ``max_episode_steps`` (``d4rl/hand_manipulation_suite/__init__.py``)."""

ADROIT_REWARD_NOTICE = "AdroitHandRelocateDense-v1, AdroitHandHammerDense-v1, AdroitHandDoorDense-v1"
"""How the notice starts that Gymnasium-Robotics 1.2.1-1.4.2 print when first imported (farama_notifications)."""


def drop_adroit_reward_notice() -> None:
    """Keep Gymnasium-Robotics from printing, on its first import, that its v1 Adroit rewards changed in 1.2.1.

    :class:`Adroit` restores D4RL's reward, so the notice concerns none of raorl's tasks, yet every command that
    builds an AntMaze or Adroit environment would print it first. Only that notice is dropped; any other the
    package carries still prints. Called when :mod:`raorl.envs` is imported, before any of its tasks imports
    Gymnasium-Robotics (a program that imported it earlier has seen the notice already).
    """
    try:
        from farama_notifications import notifications
    except ImportError:
        return
    ours = notifications.get("gymnasium_robotics", {})
    for version in [v for v, text in ours.items() if text.startswith(ADROIT_REWARD_NOTICE)]:
        del ours[version]


drop_adroit_reward_notice()

PEN_DROPPED_HEIGHT = 0.075
"""D4RL's pen task ends when the pen's height falls below this (m)."""

PEN_ORIENTATION = slice(33, 36)
PEN_DESIRED_ORIENTATION = slice(36, 39)
PEN_OFFSET = slice(39, 42)
"""Where pen's observation holds the pen's orientation, the goal's (unit vectors) and the pen's position minus the
goal's (D4RL's order: hand qpos[:-6], object position, object velocity, the two orientations, the differences)."""
PEN_GOAL_SIMILARITY = 0.95
PEN_GOAL_DISTANCE = 0.075
"""D4RL's pen reaches its goal at a step where the pen is within this distance (m) of the goal and the two
orientations' dot product exceeds the similarity."""


def pen_goal_achieved(observations: np.ndarray) -> np.ndarray:
    """Per observation, D4RL's pen ``goal_achieved`` (Gymnasium-Robotics' ``info["success"]``) of the step that led
    to it, from the observation alone (datasets keep no infos)."""
    obs = np.asarray(observations)
    similarity = np.sum(obs[..., PEN_ORIENTATION] * obs[..., PEN_DESIRED_ORIENTATION], axis=-1)
    distance = np.linalg.norm(obs[..., PEN_OFFSET], axis=-1)
    return (distance < PEN_GOAL_DISTANCE) & (similarity > PEN_GOAL_SIMILARITY)


GOAL_STEPS: dict[str, int] = {"pen": 20, "door": 25, "hammer": 25, "relocate": 25}
"""D4RL's ``evaluate_success``: an episode reached the goal if the task's ``goal_achieved`` (Gymnasium-Robotics'
``info["success"]``) held on more than this many of its steps."""


def goal_reached(task: str, success_steps: np.ndarray) -> np.ndarray:
    """Per episode, whether it reached the goal by D4RL's rule (:data:`GOAL_STEPS`), from its count of success steps."""
    return np.asarray(success_steps) > GOAL_STEPS[task]


def palm_to_object(task: str, env: Any) -> float:
    """|palm - object| of the hand-to-object reward term: the door handle, the hammer, the ball."""
    data = env.data
    if task == "door":
        palm, obj = data.site_xpos[env.grasp_site_id], data.site_xpos[env.handle_site_id]
    else:
        palm, obj = data.site_xpos[env.S_grasp_site_id], data.xpos[env.obj_body_id]
    return float(np.linalg.norm(palm - obj))


class Adroit(gym.Wrapper):
    """One of D4RL's v1 hand tasks, with D4RL's reward and episode end (module docstring)."""

    def __init__(self, task: str, render_mode: str | None = None) -> None:
        if task not in TASKS:
            raise ValueError(f"task={task!r}: unknown; known: {', '.join(TASKS)}")
        module, name = TASKS[task].split(":")
        super().__init__(getattr(importlib.import_module(module), name)(reward_type="dense", render_mode=render_mode))
        self.task = task

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        inner = self.env.unwrapped
        if self.task == "pen":
            terminated = terminated or bool(inner.data.xpos[inner.obj_body_id][2] < PEN_DROPPED_HEIGHT)
        else:
            reward = float(reward) - 0.2 * palm_to_object(self.task, inner)
        return obs, float(reward), terminated, truncated, info
