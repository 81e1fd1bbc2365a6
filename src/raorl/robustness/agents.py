"""Trained agents as the robustness evaluation sees them: a policy, its critic, and what scores them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import jax
import numpy as np

from raorl.checkpoint import params_digest


@dataclass(frozen=True, eq=False)
class Agent:
    """One trained seed of one run, as the robustness evaluation sees it (``raorl.runs.load.load_run``)."""

    name: str
    """Name of the run, used as the line label in plots."""
    algo: str
    """Base algorithm of the run (rebrac, td3bc, iql), written to the results."""
    seed: int
    """Training seed this agent is."""
    act: Callable[[jax.Array], jax.Array]
    """Raw observations (B, obs_dim) -> deterministic actions (B, act_dim); jax-traceable, differentiable."""
    q: Callable[[jax.Array, jax.Array], jax.Array] | None
    """(raw observations (B, obs_dim), actions (B, act_dim)) -> min over the critic ensemble (B,); differentiable.
    None when the run did not commit its critic: then the min_q attack is refused."""
    env_id: str
    """Gymnasium id of the task the agent is evaluated in."""
    ref_min: float
    """Return of the random reference policy (D4RL normalisation)."""
    ref_max: float
    """Return of the expert reference policy (D4RL normalisation)."""
    obs_std: np.ndarray
    """(obs_dim,) the training dataset's raw state std: the per-dimension scale of the attack ball."""
    run_dir: str
    """Run directory the agent was loaded from; with ``seed`` it identifies the agent in results."""
    weights_id: str | None = None
    """Digest of the weights (:func:`raorl.checkpoint.params_digest`); result points record it, so a resumed
    evaluation recomputes the points of an agent whose weights have been replaced. None: unknown (never stale)."""


AgentLoader = Callable[[str, int], Agent]
"""(run_dir, seed) -> Agent; must be a module-level function so spawned workers can unpickle it."""


def load_agents(run_dir: str | Path) -> list[Agent]:
    """Every seed of a run written by ``raorl train``, as robustness agents.

    The attack ball is scaled by the training dataset's raw state std, which ``raorl train``
    records in the run's config.json.
    """
    from raorl.runs.load import load_run

    run = load_run(run_dir)
    config = run.config
    obs_std = np.asarray(config["obs_std"], np.float32)
    agents = []
    for k, seed in enumerate(run.seeds):
        state = run.state(k)
        agents.append(Agent(
            name=Path(run_dir).name, algo=config["train"]["algo"], seed=seed,
            act=partial(run.algo.act, state, cfg=run.acfg),
            q=partial(run.algo.q_value, state, cfg=run.acfg) if run.has_critic else None,
            env_id=config["env_id"], ref_min=config["ref_min_score"], ref_max=config["ref_max_score"],
            obs_std=obs_std, run_dir=str(run_dir),
            weights_id=params_digest((state.actor, state.critic if run.has_critic else None, state.obs_mean,
                                      state.obs_std)),
        ))
    return agents


def load_agent(run_dir: str, seed: int) -> Agent:
    """The agent of one seed of a run: the loader spawned workers use."""
    agents = {a.seed: a for a in load_agents(run_dir)}
    if seed not in agents:
        raise ValueError(f"{run_dir}: no seed {seed} in this run (seeds: {sorted(agents)})")
    return agents[seed]
