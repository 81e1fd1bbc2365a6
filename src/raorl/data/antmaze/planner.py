"""The waypoint planner that steers the goal-reaching ant through a maze (D4RL's recipe).

D4RL's ``MazeEnv.create_navigation_policy`` runs a breadth-first search over the maze's free cells
from the ant's cell to the goal's and hands the goal-reaching policy the next cell on that path
as its goal, and the goal itself once the ant is in the goal's cell. This planner does the same,
with two deliberate differences: a waypoint is the centre of the next cell (D4RL adds fresh noise
every step), and cells are the true 4 m squares of the maze (D4RL's ``_xy_to_rowcol`` is shifted
by a quarter cell). Shortest paths are computed once per (maze, goal cell) and cached.
"""

from __future__ import annotations

import functools
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from raorl.envs.goal_ant import goal_input
from raorl.envs.maze import MAZES, Cell, Frame, Maze

STEPS: tuple[Cell, ...] = ((-1, 0), (1, 0), (0, -1), (0, 1))
"""Moves between neighbouring cells, in the order the search tries them (up, down, left, right)."""


@functools.cache
def next_cells(maze_name: str, goal: Cell) -> dict[Cell, Cell]:
    """For every free cell from which ``goal`` can be reached: the neighbour one step closer to it
    (the goal maps to itself). A breadth-first search outward from the goal."""
    maze = MAZES[maze_name]
    if not maze.is_free(goal):
        raise ValueError(f"goal {goal}: not a free cell of the {maze_name} maze")
    towards = {goal: goal}
    queue = deque([goal])
    while queue:
        cell = queue.popleft()
        for dr, dc in STEPS:
            near = (cell[0] + dr, cell[1] + dc)
            if near not in towards and maze.is_free(near):
                towards[near] = cell
                queue.append(near)
    return towards


def shortest_path(maze: Maze, start: Cell, goal: Cell) -> list[Cell]:
    """The cells from ``start`` to ``goal`` (both included) along a shortest path of neighbouring free cells."""
    towards = next_cells(maze.name, goal)
    if start not in towards:
        raise ValueError(f"start {start}: not a free cell of the {maze.name} maze from which {goal} can be reached")
    path = [start]
    while path[-1] != goal:
        path.append(towards[path[-1]])
    return path


def waypoint(frame: Frame, xy: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Where the ant at ``xy`` heads for ``target``: the centre of the next cell on a shortest path,
    or ``target`` itself from the target's cell. An ant whose torso reads as inside a wall (it brushes
    one) plans from the free neighbouring cell nearest to it."""
    maze = frame.maze
    cell, goal = frame.cell_of(xy), frame.cell_of(target)
    if not maze.is_free(cell):
        options = [(cell[0] + dr, cell[1] + dc) for dr, dc in STEPS]
        free = [c for c in options if maze.is_free(c)] or maze.free_cells()
        cell = min(free, key=lambda c: float(np.linalg.norm(frame.centre(c) - xy)))
    if cell == goal:
        return np.asarray(target, dtype=np.float64)
    step = next_cells(maze.name, goal)[cell]
    return np.asarray(target, dtype=np.float64) if step == goal else frame.centre(step)


def steer(env: Any, policy: Callable[[np.ndarray], np.ndarray], obs: np.ndarray, steps: int) -> tuple[bool, int, np.ndarray]:
    """Drive one ant episode of ``env`` (a :class:`raorl.envs.antmaze.AntMaze` just reset to ``obs``) for at most
    ``steps`` steps, the batched goal-reaching ``policy`` heading for the planner's waypoint towards ``env.goal``:
    (whether it ended by reaching the goal, the steps taken, the last observation)."""
    terminated, t = False, 0
    for t in range(1, steps + 1):
        target = waypoint(env.frame, obs[:2], env.goal)
        obs, _, terminated, truncated, _ = env.step(policy(goal_input(obs[2:], obs[:2], target)[None].astype(np.float32))[0])
        if terminated or truncated:
            break
    return bool(terminated), t, obs
