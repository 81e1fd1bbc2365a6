"""Steer one goal-reaching ant checkpoint with the waypoint planner through the planner tests' episodes
(tests/data/antmaze/test_antmaze_build.py: umaze, medium and large, seed 0, deterministic and stochastic
policy, up to 1000 steps) and print whether it reached each goal and the torso height at the end
(about 0.27 m: the ant lies upside down). Usage:

    python scripts/planner_probe.py [STEP]      (default: the best checkpoint, the one every build uses)
"""

from __future__ import annotations

import sys

import numpy as np

from raorl.data.antmaze import build as antmaze_build
from raorl.data.antmaze.planner import waypoint
from raorl.data.behaviour import ActorPolicy
from raorl.data.build import load_manifest
from raorl.data.build.manifest import load_checkpoint
from raorl.envs.antmaze import AntMaze
from raorl.envs.goal_ant import goal_input

EPISODES = (("umaze", (1, 3), (3, 2)), ("medium", (4, 4), (5, 6)), ("large", (3, 4), (3, 6)))


def main() -> None:
    params, best, manifest = antmaze_build.behaviour_actor(None)
    if len(sys.argv) > 1:
        manifest = load_manifest("antmaze")
        best = next(c for c in manifest.checkpoints if c.step == int(sys.argv[1]))
        params = load_checkpoint(manifest, best)
    print(f"checkpoint step {best.step}, evaluation return {best.return_mean:.1f}")
    for maze, start, goal in EPISODES:
        for deterministic in (True, False):
            policy = ActorPolicy(params, manifest.act_dim, manifest.hidden_dims, seed=0, deterministic=deterministic)
            env = AntMaze(maze, terminate_on_success=True)
            obs, _ = env.reset(seed=0, options={"start_cell": start, "goal_cell": goal})
            for t in range(1, 1001):
                target = waypoint(env.frame, obs[:2], env.goal)
                obs, _, terminated, truncated, _ = env.step(
                    policy(goal_input(obs[2:], obs[:2], target)[None].astype(np.float32))[0])
                if terminated or truncated:
                    break
            print(f"{maze:6s} {'deterministic' if deterministic else 'stochastic':13s} "
                  f"{'reached' if terminated else 'not reached'} after {t} steps, torso height {obs[2]:.2f} m")


if __name__ == "__main__":
    main()
