"""Steer one goal-reaching ant checkpoint with the waypoint planner through the planner tests' episodes
(tests/data/antmaze/test_antmaze_build.py: umaze, medium and large, seed 0, deterministic and stochastic
policy, up to 1000 steps) and print whether it reached each goal and the torso height at the end
(about 0.27 m: the ant lies upside down). Usage:

    python scripts/planner_probe.py [STEP]      (default: the checkpoint every AntMaze build uses)
"""

from __future__ import annotations

import argparse

from raorl.data.antmaze.planner import steer
from raorl.data.behaviour import ActorPolicy
from raorl.data.build.manifest import goal_reaching_checkpoint, load_checkpoint, load_manifest
from raorl.envs.antmaze import AntMaze

EPISODES = (("umaze", (1, 3), (3, 2)), ("medium", (4, 4), (5, 6)), ("large", (3, 4), (3, 6)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("step", type=int, nargs="?", help="checkpoint step (default: the one AntMaze builds use)")
    args = parser.parse_args()
    manifest = load_manifest("antmaze")
    step = args.step if args.step is not None else goal_reaching_checkpoint(manifest).step
    checkpoint = next(c for c in manifest.checkpoints if c.step == step)
    params = load_checkpoint(manifest, checkpoint)
    print(f"checkpoint step {checkpoint.step}, evaluation return {checkpoint.return_mean:.1f}")
    for maze, start, goal in EPISODES:
        for deterministic in (True, False):
            policy = ActorPolicy(params, manifest.act_dim, manifest.hidden_dims, seed=0, deterministic=deterministic)
            env = AntMaze(maze, terminate_on_success=True)
            obs, _ = env.reset(seed=0, options={"start_cell": start, "goal_cell": goal})
            reached, t, obs = steer(env, policy, obs, 1000)
            print(f"{maze:6s} {'deterministic' if deterministic else 'stochastic':13s} "
                  f"{'reached' if reached else 'not reached'} after {t} steps, torso height {obs[2]:.2f} m")

if __name__ == "__main__":
    main()
