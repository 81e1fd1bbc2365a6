"""What an AntMaze dataset says about its maze: D4RL's rewards, the success rate, the maze coverage, and how
many of its episodes end with the ant on its feet.

Positions are the first two numbers of D4RL's observation (raorl.envs.antmaze), in D4RL's frame for
D4RL's and the locally built data, in Gymnasium-Robotics' for Minari's (:func:`frame_of`).
"""

from __future__ import annotations

import numpy as np

from raorl.data.registry import ANTMAZE_LEVELS, antmaze_maze
from raorl.data.spec import DatasetSpec
from raorl.envs.antmaze import nominal_goal, reached
from raorl.envs.maze import MAZES, Frame


def frame_of(spec: DatasetSpec) -> Frame | None:
    """The maze and frame of an AntMaze dataset's positions, the frame of the task it is evaluated in
    (``spec.env_id``); None for other datasets and for AntMaze names without a maze."""
    if spec.family != "antmaze" or spec.level not in ANTMAZE_LEVELS:
        return None
    return Frame(MAZES[antmaze_maze(spec.level)], d4rl=spec.source != "minari")


def relabel(next_observations: np.ndarray, frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """D4RL's AntMaze rewards and terminals (``scripts/generation/relabel_antmaze_rewards.py``): 1 where
    the next state lies within 0.5 m of the evaluation goal (raorl.envs.antmaze.nominal_goal), else 0."""
    hit = reached(next_observations[:, :2], nominal_goal(frame))
    return hit.astype(np.float32), hit


def success_rate(rewards: np.ndarray, episode_starts: np.ndarray) -> float:
    """Fraction of episodes that reach the evaluation goal (a positive reward) at least once."""
    return float((np.maximum.reduceat(np.asarray(rewards) > 0, episode_starts)).mean())


def coverage(xy: np.ndarray, frame: Frame) -> float:
    """Fraction of the maze's free cells that some position lies in."""
    cells = set(map(tuple, frame.cells_of(xy).tolist()))
    free = frame.maze.free_cells()
    return sum(cell in cells for cell in free) / len(free)


def upright(observations: np.ndarray) -> np.ndarray:
    """Whether the torso's up axis points up (world z of the body z axis > 0), from D4RL's layout's quaternion
    ``[qw, qx, qy, qz]`` at columns 3:7. An ant on its back has z near 0.27 m and this false."""
    qx, qy = observations[..., 4], observations[..., 5]
    return 1.0 - 2.0 * (qx**2 + qy**2) > 0.0


def upright_at_end(next_observations: np.ndarray, episode_starts: np.ndarray) -> float:
    """Fraction of episodes whose last state has the ant on its feet (:func:`upright`)."""
    ends = np.append(np.asarray(episode_starts)[1:], len(next_observations)) - 1
    return float(upright(np.asarray(next_observations)[ends]).mean())
