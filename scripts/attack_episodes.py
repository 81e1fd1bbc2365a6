"""Why the min-Q attack raises the hopper and walker2d scores: episode lengths and distances under attack.

For one seed of a trained run, runs the same episodes clean, under the min-Q attack (10 projected
signed-gradient steps, as in the CPU protocol's robustness sweep) and under the random attack of
the same radius, and prints each episode's return, length and forward distance (change of the
root's x position), and the mean discounted return from the first state at the run's gamma: the
quantity the critic estimates and the min-Q attack tries to lower. Usage, from the repository root:

    python scripts/attack_episodes.py RUN_DIR [--seed 0] [--eps 0.05 0.1] [--episodes 5]

Output for the committed runs: results/cpu_protocol*/diagnostics/attack_episodes.txt (the first
protocol's file was written before the discounted column existed; its runs keep only their actors
now, so the min-Q attack refuses them).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

from raorl.evaluation import run_episodes
from raorl.robustness import AttackConfig, ObservationAttack, load_agent


class ForwardDistance(gym.Wrapper):
    """Records how far the root body has moved along x since the last reset, and the discounted return."""

    def __init__(self, env: gym.Env, gamma: float):
        super().__init__(env)
        self.gamma = gamma

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.x0 = float(self.env.unwrapped.data.qpos[0])
        self.distance = 0.0
        self.discounted = 0.0
        self.discount = 1.0
        return obs, info

    def step(self, action):
        out = self.env.step(action)
        self.distance = float(self.env.unwrapped.data.qpos[0]) - self.x0
        self.discounted += self.discount * float(out[1])
        self.discount *= self.gamma
        return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir")
    parser.add_argument("--seed", type=int, default=0, help="seed of the run to load")
    parser.add_argument("--eps", type=float, nargs="+", default=[0.05, 0.1], help="attack radii (x state std)")
    parser.add_argument("--episodes", type=int, default=5)
    args = parser.parse_args()
    agent = load_agent(args.run_dir, args.seed)
    gamma = float(json.loads((Path(args.run_dir) / "config.json").read_text())["algo"]["gamma"])
    conditions = [("clean", None, 0.0)] + [(kind, kind, eps) for eps in args.eps for kind in ("min_q", "random")]
    print(f"{args.run_dir} seed {args.seed}, {agent.env_id}, episodes with reset seeds 0-{args.episodes - 1}, "
          f"discounted at gamma {gamma:g}")
    for label, kind, eps in conditions:
        envs: list[ForwardDistance] = []

        def make() -> ForwardDistance:
            envs.append(ForwardDistance(gym.make(agent.env_id), gamma))
            return envs[-1]

        attack = None if kind is None else ObservationAttack(agent, AttackConfig(kind, "first", 10), eps,
                                                             args.episodes, 0)
        stats = run_episodes(make, agent.act, args.episodes, 0, attack)
        print(f"  {label:7s} eps {eps:<5g} return {np.mean(stats.returns):7.1f}  "
              f"discounted {np.mean([e.discounted for e in envs]):6.1f}  "
              f"lengths {stats.lengths.tolist()}  distance (m) {[round(e.distance, 1) for e in envs]}", flush=True)


if __name__ == "__main__":
    main()
