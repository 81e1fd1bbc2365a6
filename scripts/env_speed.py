"""Environment steps per second of the AntMaze and Adroit tasks, random actions, one process.

    python scripts/env_speed.py [STEPS]     (default 5000 steps per task)

Each task is stepped STEPS times with uniform random actions (resetting at episode ends) after one
reset; the clock covers the steps only. Prints a markdown table for docs/antmaze_adroit.md.
"""

import argparse
import time

import gymnasium as gym
import gymnasium_robotics
import numpy as np

import raorl.envs  # noqa: F401  (registers the raorl/... ids)

TASKS = [
    ("raorl/antmaze-umaze-v2", "D4RL's evaluation, D4RL's ant (0.1 s a step)"),
    ("raorl/antmaze-large-v2", "D4RL's evaluation, D4RL's ant (0.1 s a step)"),
    ("raorl/antmaze-umaze-gymnasium-v2", "D4RL's evaluation, Gymnasium's ant (0.05 s a step)"),
    ("AntMaze_UMaze-v4", "Gymnasium-Robotics as it is"),
    ("raorl/GoalAnt-v0", "the behaviour policy's open-arena task"),
    ("raorl/pen-v1", "D4RL's reward and episode end"),
    ("raorl/door-v1", "D4RL's reward and episode end"),
    ("raorl/hammer-v1", "D4RL's reward and episode end"),
    ("raorl/relocate-v1", "D4RL's reward and episode end"),
    ("AdroitHandPen-v1", "Gymnasium-Robotics as it is"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("steps", type=int, nargs="?", default=5000, help="random steps per task")
    steps = parser.parse_args().steps
    gym.register_envs(gymnasium_robotics)
    print(f"| task | what | steps/s ({steps} random steps) |\n|---|---|---:|")
    for env_id, what in TASKS:
        env = gym.make(env_id)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, (steps, *env.action_space.shape))
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        print(f"| `{env_id}` | {what} | {steps / (time.perf_counter() - start):,.0f} |")
        env.close()


if __name__ == "__main__":
    main()
