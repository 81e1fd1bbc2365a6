"""The ids raorl registers its own Gymnasium tasks under (raorl.envs), apart from both the tasks and the
dataset registry so that each can name them without importing the other."""

from __future__ import annotations


def antmaze_env_id(maze: str, d4rl_frame: bool = True) -> str:
    """The raorl task of D4RL's AntMaze evaluation in ``maze`` (raorl.envs), in D4RL's frame or
    Gymnasium-Robotics' (Minari's data)."""
    return f"raorl/antmaze-{maze}-v2" if d4rl_frame else f"raorl/antmaze-{maze}-gymnasium-v2"


def adroit_env_id(task: str) -> str:
    """The raorl task of D4RL's v1 hand task ``task`` (raorl.envs)."""
    return f"raorl/{task}-v1"


def adroit_task(env_id: str) -> str | None:
    """The hand task of an :func:`adroit_env_id` (``raorl/pen-v1`` -> pen), or None for any other id."""
    if env_id.startswith("raorl/") and env_id.endswith("-v1"):
        return env_id[len("raorl/"):-len("-v1")]
    return None


GOAL_ANT_ENV_ID = "raorl/GoalAnt-v0"
"""The goal-reaching ant the AntMaze behaviour policy trains on (raorl.envs.goal_ant)."""
