"""The scores of a run directory's metrics.jsonl: how a run's agents are evaluated, during training and again
from its agent files (``raorl eval``).

Every seed's deterministic policy runs in the run's task, episode ``i`` reset with the evaluation seed + i; the
seed of a run's evaluation at a step is :func:`eval_seed`, so re-evaluating the agent files at that seed
reproduces the logged score.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

import jax
import numpy as np

from raorl import algos
from raorl.evaluation import make_env, normalized_score, run_episodes
from raorl.runs.files import slice_seed
from raorl.runs.load import load_run


def eval_seed(first_seed: int, step: int) -> int:
    """The reset seed of the first episode of a run's evaluation at ``step`` (episode ``i`` gets this + i): one
    stream per run and step, so re-evaluating a run's agent files at that seed reproduces the logged score."""
    return first_seed * 1_000_003 + step


@partial(jax.jit, static_argnames=("algo_name", "acfg"))
def act_batch(state: Any, obs: jax.Array, algo_name: str, acfg: Any) -> jax.Array:
    """Deterministic actions of one seed's policy for raw observations; compiled once per config."""
    return algos.ALGOS[algo_name].act(state, obs, acfg)


def evaluate_states(algo_name: str, acfg: Any, states: Any, n_seeds: int, env_id: str,
                    episodes: int, seed: int, ref: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Normalised score (mean, std over episodes) of every seed's deterministic policy, episode ``i`` reset with
    ``seed + i``."""
    means, stds = np.zeros(n_seeds), np.zeros(n_seeds)
    for k in range(n_seeds):
        state = slice_seed(states, k)
        policy = lambda o, state=state: act_batch(state, o, algo_name, acfg)  # noqa: E731
        stats = run_episodes(lambda: make_env(env_id), policy, episodes, seed=seed)
        scores = normalized_score(stats.returns, *ref)
        means[k], stds[k] = scores.mean(), scores.std()
    return means, stds


def evaluate_run(run_dir: str | Path, episodes: int = 10, seed: int = 12345) -> dict[str, Any]:
    """Re-evaluate every seed of a run (``raorl eval``)."""
    run = load_run(run_dir)
    c = run.config
    means, stds = evaluate_states(run.config["train"]["algo"], run.acfg, run.states, len(run.seeds), c["env_id"], episodes,
                                  seed=seed, ref=(c["ref_min_score"], c["ref_max_score"]))
    return {"run_dir": str(run_dir), "step": run.step, "seeds": run.seeds, "episodes": episodes,
            "score_mean": means.tolist(), "score_std": stds.tolist(),
            "mean_over_seeds": float(means.mean()), "std_over_seeds": float(means.std())}
