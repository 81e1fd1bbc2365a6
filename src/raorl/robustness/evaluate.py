"""Evaluating agents over the points of a robustness sweep: resumable, optionally in spawned worker processes."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterable, Sequence
from functools import partial
from pathlib import Path

import jax
from tqdm import tqdm

from raorl.evaluation import normalized_score, run_episodes
from raorl.robustness.agents import Agent, AgentLoader
from raorl.robustness.attacks import ObservationAttack
from raorl.robustness.dynamics import make_perturbed_env
from raorl.robustness.records import (
    POINTS_FILE,
    Condition,
    RobustnessRecord,
    append_point,
    read_points,
    write_points,
    write_results,
)
from raorl.robustness_grid import DEFAULT_ATTACK_STEPS, RobustnessGrid


def robustness_conditions(
    attack: str | None = None,
    eps: Sequence[float] | None = None,
    dynamics: str | None = None,
    ratios: Sequence[float] | None = None,
    attack_order: str = "first",
    attack_steps: int = DEFAULT_ATTACK_STEPS,
) -> list[Condition]:
    """The points of one sweep: an attack over ``eps`` or a dynamics factor over ``ratios``, checked as a
    :class:`~raorl.robustness_grid.RobustnessGrid` (the rules of ``raorl robustness`` and the sweep YAMLs).

    ``mass_friction`` is the full grid ``ratios x ratios`` (mass ratio, friction ratio).
    """
    if attack is not None and ratios is not None:
        raise ValueError("ratios go with dynamics, not with an attack (use eps)")
    if dynamics is not None and eps is not None:
        raise ValueError("eps goes with an attack, not with dynamics (use ratios)")
    given = {"eps": tuple(eps)} if eps is not None else {"ratios": tuple(ratios)} if ratios is not None else {}
    grid = RobustnessGrid(attack=attack, dynamics=dynamics, attack_order=attack_order, attack_steps=attack_steps,
                          **given)
    if grid.attack is not None:
        order = None if grid.attack == "random" else grid.attack_order
        steps = grid.attack_steps if order == "first" else None
        return [Condition(grid.attack, eps=e, attack_order=order, attack_steps=steps) for e in grid.eps]
    if grid.dynamics == "mass_friction":
        return [Condition(grid.dynamics, mass_ratio=m, friction_ratio=f) for m in grid.ratios for f in grid.ratios]
    return [Condition(grid.dynamics, **{f"{grid.dynamics}_ratio": r}) for r in grid.ratios]


def evaluate_point(agent: Agent, condition: Condition, episodes: int, seed: int,
                   max_episode_steps: int | None = None, run_dir: str | None = None) -> RobustnessRecord:
    """Evaluate one agent at one condition with :func:`raorl.evaluation.run_episodes`.

    ``run_dir`` is how the record names the agent's run (default ``agent.run_dir``);
    :func:`evaluate_robustness` writes it relative to the results folder, so that result files carry
    no path of the machine that wrote them."""
    policy = jax.jit(agent.act)
    make = partial(make_perturbed_env, agent.env_id, condition, max_episode_steps)
    attack = condition.attack()
    transform = None if attack is None else ObservationAttack(agent, attack, condition.eps, episodes, seed)
    stats = run_episodes(make, policy, episodes, seed, obs_transform=transform)
    scores = normalized_score(stats.returns, agent.ref_min, agent.ref_max)
    return RobustnessRecord(
        run=agent.name, run_dir=str(agent.run_dir) if run_dir is None else run_dir, algorithm=agent.algo, seed=int(agent.seed), env_id=agent.env_id,
        condition=condition, episodes=episodes, eval_seed=seed, max_episode_steps=max_episode_steps,
        returns=tuple(float(r) for r in stats.returns),
        return_mean=float(stats.returns.mean()), return_std=float(stats.returns.std()),
        score_mean=float(scores.mean()), score_std=float(scores.std()), weights_id=agent.weights_id,
    )


_Task = tuple[AgentLoader, str, int, Condition, int, int, int | None, str]


def _evaluate_task(task: _Task) -> RobustnessRecord:
    """Worker entry point: rebuild the agent from (run_dir, seed), then evaluate one point."""
    loader, run_dir, seed, condition, episodes, eval_seed, max_episode_steps, label = task
    agent = loader(run_dir, seed)
    if (str(agent.run_dir), int(agent.seed)) != (run_dir, seed):
        raise ValueError(f"loader({run_dir!r}, {seed}) returned the agent of {agent.run_dir!r} seed {agent.seed}")
    return evaluate_point(agent, condition, episodes, eval_seed, max_episode_steps, label)


def evaluate_robustness(
    agents: Sequence[Agent],
    *,
    attack: str | None = None,
    eps: Sequence[float] | None = None,
    dynamics: str | None = None,
    ratios: Sequence[float] | None = None,
    episodes: int,
    seed: int,
    out_dir: str | Path,
    workers: int = 1,
    attack_steps: int = DEFAULT_ATTACK_STEPS,
    attack_order: str = "first",
    loader: AgentLoader | None = None,
    max_episode_steps: int | None = None,
    progress: bool = True,
    redo: bool = False,
) -> list[RobustnessRecord]:
    """Evaluate every agent at every point of one sweep; resumable, results in ``out_dir``.

    Give ``attack`` (with ``eps``, default :data:`DEFAULT_EPS`) or ``dynamics`` (with ``ratios``,
    default :data:`DEFAULT_RATIOS`). Each finished point is appended to ``out_dir/points.jsonl``;
    points already there (same run_dir, seed, condition, episodes, seed, max_episode_steps) are
    not recomputed, unless they record other weights than the agent's (a retrained run), which replace them. At the end ``results.json`` and ``results.csv`` are rewritten with every point
    in the directory (so several sweeps may share one directory). ``workers > 1`` evaluates points
    in spawned processes, which rebuild each agent with ``loader(run_dir, seed)``. ``redo`` first
    removes this sweep's points from ``points.jsonl`` (the directory's other points stay) and computes
    them again: for results the evaluation code has since changed. Returns the records of this sweep
    in the order agents x conditions.
    """
    conditions = robustness_conditions(attack, eps, dynamics, ratios, attack_order, attack_steps)
    if not agents:
        raise ValueError("no agents to evaluate")
    if episodes < 1 or workers < 1:
        raise ValueError(f"episodes and workers must be >= 1, got {episodes} and {workers}")
    if workers > 1 and loader is None:
        raise ValueError("workers > 1 needs a loader(run_dir, seed) -> Agent to rebuild agents in the workers")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    points_path = out_dir / POINTS_FILE
    done = {r.key: r for r in read_points(points_path, repair=True)}
    pairs = [(agent, condition) for agent in agents for condition in conditions]
    keys = [(_relative(a.run_dir, out_dir), int(a.seed), c, episodes, seed, max_episode_steps) for a, c in pairs]
    # redo: every point of this sweep; otherwise the points of agents whose weights were replaced since
    drop = [k for (agent, _), k in zip(pairs, keys) if k in done and (redo or done[k].stale_for(agent.weights_id))]
    if drop:
        for k in drop:
            del done[k]
        write_points(points_path, list(done.values()))
    todo = [pair for pair, key in zip(pairs, keys) if key not in done]

    with tqdm(total=len(keys), initial=len(keys) - len(todo), desc="robustness", disable=not progress) as bar:
        for record in _run_points(todo, episodes, seed, max_episode_steps, workers, loader, out_dir):
            append_point(points_path, record)
            done[record.key] = record
            bar.update(1)

    write_results(list(done.values()), out_dir)
    return [done[k] for k in keys]


def _relative(run_dir: str | Path, out_dir: Path) -> str:
    """The run directory as result files in ``out_dir`` name it: relative to ``out_dir``."""
    return os.path.relpath(Path(run_dir).resolve(), out_dir.resolve())


def _run_points(todo: list[tuple[Agent, Condition]], episodes: int, seed: int, max_episode_steps: int | None,
                workers: int, loader: AgentLoader | None, out_dir: Path) -> Iterable[RobustnessRecord]:
    if workers == 1 or len(todo) <= 1:
        for agent, condition in todo:
            yield evaluate_point(agent, condition, episodes, seed, max_episode_steps, _relative(agent.run_dir, out_dir))
        return
    assert loader is not None  # checked by the caller
    tasks = [(loader, str(a.run_dir), int(a.seed), c, episodes, seed, max_episode_steps, _relative(a.run_dir, out_dir))
             for a, c in todo]
    # spawn, not fork: a forked child would inherit JAX's and MuJoCo's threads in an unknown state
    with multiprocessing.get_context("spawn").Pool(min(workers, len(tasks))) as pool:
        yield from pool.imap_unordered(_evaluate_task, tasks)
