"""Gymnasium ids of the tasks raorl evaluates on beyond Gymnasium's own; importing this registers them.

* ``raorl/antmaze-<umaze|medium|large>-v2``: D4RL's AntMaze evaluation (v2: a goal drawn per
  episode) in D4RL's frame, on D4RL's ant model (:mod:`raorl.envs.antmaze`); for D4RL's files and
  the datasets built here;
* ``raorl/antmaze-<maze>-gymnasium-v2``: the same task in Gymnasium-Robotics' frame on its ant, for
  Minari's ``D4RL/antmaze`` data;
* ``raorl/<pen|door|hammer|relocate>-v1``: D4RL's v1 hand tasks (:mod:`raorl.envs.adroit`);
* ``raorl/GoalAnt-v0``: the goal-reaching ant of the AntMaze behaviour policy (:mod:`raorl.envs.goal_ant`).

Every entry point is a string, so registering imports neither MuJoCo nor Gymnasium-Robotics.
"""

from __future__ import annotations

import gymnasium as gym

from raorl.env_ids import GOAL_ANT_ENV_ID, adroit_env_id, antmaze_env_id
from raorl.envs.adroit import EPISODE_STEPS as ADROIT_STEPS
from raorl.envs.antmaze import EPISODE_STEPS as ANTMAZE_STEPS


def register() -> None:
    """Register every id above with Gymnasium (again is harmless)."""
    for maze in ANTMAZE_STEPS:
        for d4rl_frame in (True, False):
            env_id = antmaze_env_id(maze, d4rl_frame)
            if env_id not in gym.registry:
                gym.register(env_id, entry_point="raorl.envs.antmaze:AntMaze", max_episode_steps=ANTMAZE_STEPS[maze],
                             kwargs={"maze": maze, "d4rl": d4rl_frame})
    for task, steps in ADROIT_STEPS.items():
        if adroit_env_id(task) not in gym.registry:
            gym.register(adroit_env_id(task), entry_point="raorl.envs.adroit:Adroit", max_episode_steps=steps,
                         kwargs={"task": task})
    if GOAL_ANT_ENV_ID not in gym.registry:
        gym.register(GOAL_ANT_ENV_ID, entry_point="raorl.envs.goal_ant:GoalAnt", max_episode_steps=1000)


register()
