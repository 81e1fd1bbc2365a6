"""The behaviour-policy figures of results/budget_check/README.md, from the shipped SAC checkpoint alone.

    python scripts/behaviour_baseline.py > results/budget_check/behaviour_baseline.txt

Prints the step-80k hopper actor's return (10 episodes, seeds 0-9) acting stochastically (as when
the medium dataset was built) and deterministically (tanh of the mean, what an offline agent that
clones it perfectly would do), and the mean ||a_sampled - tanh(mean)||^2 over 3000 steps: how far
the data's actions lie from the behaviour policy's own deterministic action.
"""

from __future__ import annotations

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np

from raorl.checkpoint import load_params
from raorl.data.behaviour import ActorPolicy, SACConfig, default_asset_dir, sac_act
from raorl.data.registry import REF_SCORES
from raorl.evaluation import run_episodes

ENV_ID, STEP, EPISODES, SPREAD_STEPS = "Hopper-v5", 80_000, 10, 3000


def main() -> None:
    params = load_params(default_asset_dir("hopper") / f"actor_{STEP:07d}.safetensors")
    hidden = SACConfig().hidden_dims
    lo, hi = REF_SCORES["hopper"]
    for deterministic in (False, True):
        policy = ActorPolicy(params, 3, hidden, seed=0, deterministic=deterministic)
        stats = run_episodes(lambda: gym.make(ENV_ID), policy, EPISODES, seed=0)
        print(f"{'deterministic' if deterministic else 'stochastic'}: return {stats.mean:.1f} ± {stats.std:.1f}, "
              f"normalised {100 * (stats.mean - lo) / (hi - lo):.1f}, episode length {stats.lengths.mean():.1f}")
    p = jax.tree_util.tree_map(jnp.asarray, params)
    env, key, spread = gym.make(ENV_ID), jax.random.PRNGKey(0), []
    obs, _ = env.reset(seed=0)
    for _ in range(SPREAD_STEPS):
        key, k = jax.random.split(key)
        o = jnp.asarray(obs[None], jnp.float32)
        a = np.asarray(sac_act(p, o, k, 3, hidden, False))[0]
        spread.append(float(((a - np.asarray(sac_act(p, o, k, 3, hidden, True))[0]) ** 2).sum()))
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            obs, _ = env.reset()
    print(f"mean ||a_sampled - tanh(mean)||^2 over {SPREAD_STEPS} steps: {np.mean(spread):.3f}")


if __name__ == "__main__":
    main()
