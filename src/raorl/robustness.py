"""Robustness of trained agents: attacked observations and changed dynamics (paper Section 5.3).

Two families of perturbation, each swept over a grid of magnitudes, for every seed of every run:

* **Observation attacks** (RORL's evaluation protocol, Yang et al. 2022, and their
  ``attackers/attacker.py``). At every step the raw observation ``s`` is replaced by an ``s~`` in
  the L-inf ball ``|s~ - s| <= eps * std`` (``std`` = the dataset's per-dimension state std):

  - ``random``: ``s~`` uniform in the ball;
  - ``min_q``: minimise the agent's own critic ``Q(s, pi(s~))``. As in RORL the critic is evaluated
    at the *true* state with the action the policy takes at the *perturbed* state: the attacker
    picks what the agent sees so that what it then does is worst by its own value estimate;
  - ``action_diff``: maximise ``||pi(s~) - pi(s)||^2`` (RORL maximises a KL between Gaussian
    policies; our agents are deterministic, so the squared action distance takes its place).

  Each non-random attack comes in two orders. *Zero order* (RORL's default): the best of 50
  uniform samples in the ball and the clean state. *First order*: ``k`` signed-gradient steps of
  size ``eps * std / k`` projected back onto the ball (PGD, Madry et al. 2018). ``min_q`` starts
  at the clean state, so ``k = 1`` is exactly the FGSM step of the paper's Eq. 5 and ``k`` steps
  reach every corner of the ball; ``action_diff`` starts at a uniform point of the ball as RORL
  does, because the gradient of ``||pi(s~) - pi(s)||^2`` vanishes at ``s~ = s`` and a clean start
  would never move.

  Randomness is reproducible: the key of episode ``i`` at time step ``t`` is
  ``fold_in(fold_in(key(seed), i), t)``, so the noise an episode meets depends neither on the
  other episodes in the batch nor on eps (the same uniform draws are rescaled, which gives
  common random numbers along an eps curve and across agents).

* **Changed dynamics** (RAPPO's protocol, Lien et al. 2023): the simulator's body
  masses (``model.body_mass``), friction coefficients (``model.geom_friction``) or gravity
  (``model.opt.gravity``) are set to ``ratio x`` their nominal values, one factor at a time, or
  on a mass x friction grid. All three friction columns (sliding, torsional, rolling) are scaled,
  as RAPPO's evaluation code writes each geom's whole friction vector; the v5 locomotion tasks use
  condim-3 contacts, in which only the sliding coefficient acts, so this equals scaling the sliding
  column. Only ``body_mass`` is scaled (not ``body_inertia``), as in RAPPO's code.

Results are appended point by point to ``points.jsonl`` in the output directory, so an interrupted
evaluation restarted with the same directory computes only the missing points; ``results.json`` and
``results.csv`` hold every point of the directory once the evaluation finishes.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
import tyro
from matplotlib.figure import Figure
from tqdm import tqdm

from raorl.checkpoint import atomic_write_bytes
from raorl.evaluation import make_env, normalized_score, run_episodes
from raorl.robustness_grid import (
    ATTACKS,
    DEFAULT_EPS,
    DEFAULT_RATIOS,
    DYNAMICS,
    ORDERS,
    RobustnessGrid,
    check_magnitudes,
    check_one_perturbation,
)

ZERO_ORDER_SAMPLES = 50
"""Random candidates of a zero-order attack (RORL's ``num_samples``); the clean state is added."""

POINTS_FILE = "points.jsonl"
RESULTS_JSON = "results.json"
RESULTS_CSV = "results.csv"


class ResultsError(ValueError):
    """A robustness results file that cannot be read; the message names the file and the field."""


@dataclass(frozen=True, eq=False)
class Agent:
    """One trained seed of one run, as the robustness evaluation sees it (``raorl.train.load_run``)."""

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


AgentLoader = Callable[[str, int], Agent]
"""(run_dir, seed) -> Agent; must be a module-level function so spawned workers can unpickle it."""


def load_agents(run_dir: str | Path) -> list[Agent]:
    """Every seed of a run written by ``raorl train``, as robustness agents.

    The attack ball is scaled by the training dataset's raw state std, which ``raorl train``
    records in the run's config.json.
    """
    from raorl.train import load_run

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
        ))
    return agents


def load_agent(run_dir: str, seed: int) -> Agent:
    """The agent of one seed of a run: the loader spawned workers use."""
    agents = {a.seed: a for a in load_agents(run_dir)}
    if seed not in agents:
        raise ValueError(f"{run_dir}: no seed {seed} in this run (seeds: {sorted(agents)})")
    return agents[seed]


@dataclass(frozen=True)
class AttackConfig:
    """How observations are attacked; hashable, so it is a static argument of the jitted attack."""

    kind: str
    """random, min_q or action_diff."""
    order: str = "first"
    """first: signed-gradient steps (PGD); zero: best of random samples (ignored by random)."""
    steps: int = 10
    """Gradient steps of a first-order attack, each of size eps * std / steps."""
    samples: int = ZERO_ORDER_SAMPLES
    """Random candidates of a zero-order attack (the clean state is always a candidate too)."""

    def __post_init__(self) -> None:
        if self.kind not in ATTACKS:
            raise ValueError(f"unknown attack {self.kind!r}; known: {', '.join(ATTACKS)}")
        if self.order not in ORDERS:
            raise ValueError(f"unknown attack order {self.order!r}; known: {', '.join(ORDERS)}")
        if self.steps < 1 or self.samples < 1:
            raise ValueError(f"attack steps and samples must be >= 1, got {self.steps} and {self.samples}")


@dataclass(frozen=True)
class Condition:
    """One perturbation setting at which an agent is evaluated (a point of a robustness sweep)."""

    perturbation: str
    """One of ATTACKS (observation attack) or DYNAMICS (changed simulator parameters)."""
    eps: float = 0.0
    """Attack radius in units of the dataset's state std (0 for dynamics)."""
    mass_ratio: float = 1.0
    """Factor on every body mass."""
    friction_ratio: float = 1.0
    """Factor on every geom friction coefficient."""
    gravity_ratio: float = 1.0
    """Factor on the gravity vector."""
    attack_order: str | None = None
    """first or zero for min_q / action_diff; None for random and for dynamics."""
    attack_steps: int | None = None
    """Gradient steps of a first-order attack; None otherwise."""

    @property
    def magnitude(self) -> float | None:
        """The swept value of a one-factor sweep (eps or the ratio); None on the mass x friction grid."""
        return {
            "mass": self.mass_ratio,
            "friction": self.friction_ratio,
            "gravity": self.gravity_ratio,
            "mass_friction": None,
        }.get(self.perturbation, self.eps)

    @property
    def label(self) -> str:
        """Human-readable name of the sweep this point belongs to (a plot panel title)."""
        return self.perturbation if self.attack_order is None else f"{self.perturbation} ({self.attack_order} order)"

    def attack(self) -> AttackConfig | None:
        if self.perturbation not in ATTACKS:
            return None
        return AttackConfig(self.perturbation, self.attack_order or "first", self.attack_steps or 1)


@dataclass(frozen=True)
class RobustnessRecord:
    """The evaluation of one agent at one condition."""

    run: str
    """Run name (Agent.name)."""
    run_dir: str
    """Run directory of the agent."""
    algorithm: str
    """Base algorithm of the run."""
    seed: int
    """Training seed of the agent."""
    env_id: str
    """Gymnasium task evaluated in."""
    condition: Condition
    """The perturbation."""
    episodes: int
    """Number of evaluation episodes."""
    eval_seed: int
    """Episode i was reset with eval_seed + i; the attack keys derive from it too."""
    max_episode_steps: int | None
    """Episode length cap passed to gymnasium.make (None: the task's own time limit)."""
    returns: tuple[float, ...]
    """Undiscounted return of every episode."""
    return_mean: float
    return_std: float
    score_mean: float
    """Mean D4RL-normalised score of the episodes."""
    score_std: float

    @property
    def key(self) -> tuple[Any, ...]:
        """What makes two records the same point: a restart skips a point whose key is on disk."""
        return (self.run_dir, self.seed, self.condition, self.episodes, self.eval_seed, self.max_episode_steps)

    def to_row(self) -> dict[str, Any]:
        """A flat dict (condition fields inlined, the derived magnitude added) for JSON and CSV."""
        row = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "condition"}
        row.update(asdict(self.condition), magnitude=self.condition.magnitude, returns=list(self.returns))
        return row

    @classmethod
    def from_row(cls, row: Mapping[str, Any], source: str) -> RobustnessRecord:
        """Inverse of :meth:`to_row`; ``source`` (file and line) goes into every error message."""

        def get(name: str, kind: Callable[[Any], Any], optional: bool = False) -> Any:
            if name not in row:
                raise ResultsError(f"{source}: missing field {name!r}")
            value = row[name]
            if value is None and optional:
                return None
            try:
                return kind(value)
            except (TypeError, ValueError) as err:
                raise ResultsError(f"{source}: field {name!r} has bad value {value!r}") from err

        condition = Condition(
            perturbation=get("perturbation", str),
            eps=get("eps", float),
            mass_ratio=get("mass_ratio", float),
            friction_ratio=get("friction_ratio", float),
            gravity_ratio=get("gravity_ratio", float),
            attack_order=get("attack_order", str, optional=True),
            attack_steps=get("attack_steps", int, optional=True),
        )
        if condition.perturbation not in ATTACKS + DYNAMICS:
            raise ResultsError(f"{source}: field 'perturbation' has unknown value {condition.perturbation!r}")
        return cls(
            run=get("run", str),
            run_dir=get("run_dir", str),
            algorithm=get("algorithm", str),
            seed=get("seed", int),
            env_id=get("env_id", str),
            condition=condition,
            episodes=get("episodes", int),
            eval_seed=get("eval_seed", int),
            max_episode_steps=get("max_episode_steps", int, optional=True),
            returns=get("returns", lambda v: tuple(float(x) for x in v)),
            return_mean=get("return_mean", float),
            return_std=get("return_std", float),
            score_mean=get("score_mean", float),
            score_std=get("score_std", float),
        )


# --------------------------------------------------------------------------- observation attacks


def _uniform(keys: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """One U(-1, 1) draw of ``shape`` per key: (B,) keys -> (B, *shape)."""
    # drawn flat and reshaped: XLA:CPU takes seconds to compile threefry for a multi-dim shape
    size = math.prod(shape)
    return jax.vmap(lambda k: jax.random.uniform(k, (size,), minval=-1.0, maxval=1.0).reshape(shape))(keys)


def _project(adv: jax.Array, obs: jax.Array, radius: jax.Array) -> jax.Array:
    """Projection onto the L-inf ball ``|adv - obs| <= radius`` (per dimension)."""
    return jnp.clip(adv, obs - radius, obs + radius)


def _objective(
    kind: str, act: Callable[[jax.Array], jax.Array], q: Callable[[jax.Array, jax.Array], jax.Array]
) -> Callable[[jax.Array, jax.Array], jax.Array]:
    """(true obs, perturbed obs) -> (B,) value the attacker minimises."""
    if kind == "min_q":
        return lambda obs, adv: q(obs, act(adv))
    return lambda obs, adv: -jnp.sum((act(adv) - act(obs)) ** 2, axis=-1)


def _first_order(
    keys: jax.Array, obs: jax.Array, radius: jax.Array, objective: Callable[[jax.Array, jax.Array], jax.Array],
    cfg: AttackConfig,
) -> jax.Array:
    """PGD: ``cfg.steps`` steps ``s~ <- proj(s~ - eps/k * sign(grad objective))``."""
    start = obs if cfg.kind == "min_q" else obs + radius * _uniform(keys, obs.shape[-1:])
    # rows are independent (act and q act row-wise), so the gradient of the sum is per-row
    grad = jax.grad(lambda adv: jnp.sum(objective(obs, adv)))
    step = radius / cfg.steps

    def body(_: int, adv: jax.Array) -> jax.Array:
        return _project(adv - step * jnp.sign(grad(adv)), obs, radius)

    return jax.lax.fori_loop(0, cfg.steps, body, start)


def _zero_order(
    keys: jax.Array, obs: jax.Array, radius: jax.Array, objective: Callable[[jax.Array, jax.Array], jax.Array],
    cfg: AttackConfig,
) -> jax.Array:
    """Best of the clean state and ``cfg.samples`` uniform points of the ball (RORL's zero order)."""
    batch, dim = obs.shape
    deltas = jnp.concatenate([jnp.zeros((batch, 1, dim), obs.dtype), radius * _uniform(keys, (cfg.samples, dim))], 1)
    candidates = obs[:, None, :] + deltas
    n = cfg.samples + 1
    values = objective(jnp.repeat(obs, n, axis=0), candidates.reshape(batch * n, dim)).reshape(batch, n)
    # the clean state is candidate 0, so ties (e.g. eps = 0) keep it
    best = jnp.argmin(values, axis=1)
    return jnp.take_along_axis(candidates, best[:, None, None], axis=1)[:, 0]


@partial(jax.jit, static_argnames=("act", "q", "cfg"))
def perturb_observations(
    keys: jax.Array,
    obs: jax.Array,
    radius: jax.Array,
    act: Callable[[jax.Array], jax.Array],
    q: Callable[[jax.Array, jax.Array], jax.Array],
    cfg: AttackConfig,
) -> jax.Array:
    """Attacked observations ``s~`` with ``|s~ - s| <= radius`` per dimension (RORL's attacks).

    ``keys``: (B,) PRNG keys, one per row; ``obs``: (B, obs_dim) raw observations; ``radius``:
    (obs_dim,) = eps * state std. ``act`` and ``q`` are static (hashed by identity), so one agent
    compiles once per batch shape and every eps reuses the compilation.
    """
    if cfg.kind == "random":
        adv = obs + radius * _uniform(keys, obs.shape[-1:])
    elif cfg.order == "first":
        adv = _first_order(keys, obs, radius, _objective(cfg.kind, act, q), cfg)
    else:
        adv = _zero_order(keys, obs, radius, _objective(cfg.kind, act, q), cfg)
    return _project(adv, obs, radius)


@jax.jit
def step_keys(key: jax.Array, episode_ids: jax.Array, t: jax.Array) -> jax.Array:
    """The attack key of each episode at time step ``t``: ``fold_in(fold_in(key, episode), t)``."""
    return jax.vmap(lambda i: jax.random.fold_in(jax.random.fold_in(key, i), t))(episode_ids)


class ObservationAttack:
    """The ``obs_transform`` of :func:`raorl.evaluation.run_episodes` that attacks every observation.

    ``run_episodes`` calls it once per lock-step step and all episodes start together, so the call
    count is the time step of every episode still running. Batches are padded to ``n_episodes``
    rows so the jitted attack sees one shape however many episodes are still running.
    """

    def __init__(self, agent: Agent, cfg: AttackConfig, eps: float, n_episodes: int, seed: int) -> None:
        obs_std = np.asarray(agent.obs_std, dtype=np.float32)
        if obs_std.ndim != 1 or not np.all(np.isfinite(obs_std)) or np.any(obs_std < 0):
            raise ValueError(f"{agent.run_dir}: field obs_std must be a finite non-negative (obs_dim,) vector")
        if cfg.kind == "min_q" and agent.q is None:
            raise ValueError(f"{agent.run_dir}: the min_q attack needs the agent's critic, but the run's agent files "
                             f"hold only the actor (trained with save_critic=False)")
        self._agent = agent
        self._cfg = cfg
        self._radius = jnp.asarray(np.float32(eps) * obs_std)
        self._n = n_episodes
        self._key = jax.random.key(seed)
        self._t = 0

    def __call__(self, obs: np.ndarray, episode_ids: np.ndarray) -> np.ndarray:
        rows, dim = obs.shape
        if dim != self._radius.shape[0]:
            raise ValueError(
                f"{self._agent.run_dir}: field obs_std has {self._radius.shape[0]} dims but "
                f"{self._agent.env_id} observations have {dim}"
            )
        pad = self._n - rows
        padded = np.concatenate([obs, np.repeat(obs[:1], pad, axis=0)]).astype(np.float32)
        ids = np.concatenate([episode_ids, np.repeat(episode_ids[:1], pad)]).astype(np.int32)
        keys = step_keys(self._key, jnp.asarray(ids), jnp.int32(self._t))
        adv = perturb_observations(keys, jnp.asarray(padded), self._radius, self._agent.act, self._agent.q, self._cfg)
        self._t += 1
        return np.asarray(adv)[:rows]


# --------------------------------------------------------------------------- changed dynamics


class ScaledDynamics(gym.Wrapper):
    """Sets body masses, friction and gravity of a MuJoCo task to ratios of their nominal values.

    The nominal values are read once, when the wrapper is built, and the scaled values are
    written from them again at every reset: ratios never compound, and every episode simulates
    the intended model even if something else edited it in between.
    """

    def __init__(self, env: gym.Env, mass_ratio: float = 1.0, friction_ratio: float = 1.0,
                 gravity_ratio: float = 1.0) -> None:
        super().__init__(env)
        model = getattr(env.unwrapped, "model", None)
        if model is None or not hasattr(model, "body_mass"):
            raise ValueError(f"{env.spec.id if env.spec else env}: changed dynamics need a MuJoCo task (env.unwrapped.model)")
        self.ratios = (float(mass_ratio), float(friction_ratio), float(gravity_ratio))
        self._nominal = (model.body_mass.copy(), model.geom_friction.copy(), model.opt.gravity.copy())
        self._apply()

    def _apply(self) -> None:
        model = self.env.unwrapped.model
        mass, friction, gravity = self.ratios
        model.body_mass[:] = self._nominal[0] * mass
        model.geom_friction[:] = self._nominal[1] * friction
        model.opt.gravity[:] = self._nominal[2] * gravity

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._apply()
        return self.env.reset(**kwargs)


def make_perturbed_env(env_id: str, condition: Condition | None = None, max_episode_steps: int | None = None) -> gym.Env:
    """The task ``env_id``, with changed dynamics when ``condition`` is a dynamics perturbation."""
    env = make_env(env_id, **({} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}))
    if condition is None or condition.perturbation not in DYNAMICS:
        return env
    return ScaledDynamics(env, condition.mass_ratio, condition.friction_ratio, condition.gravity_ratio)


# --------------------------------------------------------------------------- evaluation


def robustness_conditions(
    attack: str | None = None,
    eps: Sequence[float] | None = None,
    dynamics: str | None = None,
    ratios: Sequence[float] | None = None,
    attack_order: str = "first",
    attack_steps: int = 10,
) -> list[Condition]:
    """The points of one sweep: an attack over ``eps`` or a dynamics factor over ``ratios``.

    ``mass_friction`` is the full grid ``ratios x ratios`` (mass ratio, friction ratio).
    """
    check_one_perturbation(attack, dynamics)
    if attack is not None:
        if ratios is not None:
            raise ValueError("ratios go with dynamics, not with an attack (use eps)")
        cfg = AttackConfig(attack, attack_order, attack_steps)
        order = None if attack == "random" else cfg.order
        steps = cfg.steps if order == "first" else None
        return [Condition(attack, eps=e, attack_order=order, attack_steps=steps)
                for e in check_magnitudes(DEFAULT_EPS if eps is None else eps, "eps", positive=False)]
    if dynamics not in DYNAMICS:
        raise ValueError(f"unknown dynamics perturbation {dynamics!r}; known: {', '.join(DYNAMICS)}")
    if eps is not None:
        raise ValueError("eps goes with an attack, not with dynamics (use ratios)")
    values = check_magnitudes(DEFAULT_RATIOS if ratios is None else ratios, "ratios", positive=True)
    if dynamics == "mass_friction":
        return [Condition(dynamics, mass_ratio=m, friction_ratio=f) for m in values for f in values]
    return [Condition(dynamics, **{f"{dynamics}_ratio": r}) for r in values]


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
        score_mean=float(scores.mean()), score_std=float(scores.std()),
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
    attack_steps: int = 10,
    attack_order: str = "first",
    loader: AgentLoader | None = None,
    max_episode_steps: int | None = None,
    progress: bool = True,
) -> list[RobustnessRecord]:
    """Evaluate every agent at every point of one sweep; resumable, results in ``out_dir``.

    Give ``attack`` (with ``eps``, default :data:`DEFAULT_EPS`) or ``dynamics`` (with ``ratios``,
    default :data:`DEFAULT_RATIOS`). Each finished point is appended to ``out_dir/points.jsonl``;
    points already there (same run_dir, seed, condition, episodes, seed, max_episode_steps) are
    not recomputed. At the end ``results.json`` and ``results.csv`` are rewritten with every point
    in the directory (so several sweeps may share one directory). ``workers > 1`` evaluates points
    in spawned processes, which rebuild each agent with ``loader(run_dir, seed)``. Returns the
    records of this sweep in the order agents x conditions.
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
    done = {r.key: r for r in _read_points(points_path, repair=True)}

    todo: list[tuple[Agent, Condition]] = []
    keys: list[tuple[Any, ...]] = []
    for agent in agents:
        for condition in conditions:
            key = (_relative(agent.run_dir, out_dir), int(agent.seed), condition, episodes, seed, max_episode_steps)
            keys.append(key)
            if key not in done:
                todo.append((agent, condition))

    with tqdm(total=len(keys), initial=len(keys) - len(todo), desc="robustness", disable=not progress) as bar:
        for record in _run_points(todo, episodes, seed, max_episode_steps, workers, loader, out_dir):
            _append_point(points_path, record)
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


# --------------------------------------------------------------------------- result files


def _append_point(path: Path, record: RobustnessRecord) -> None:
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(record.to_row()) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _read_points(path: Path, repair: bool = False) -> list[RobustnessRecord]:
    """Records of a points.jsonl; a last line cut short by an interruption is skipped (and with
    ``repair`` removed from the file, so the next append starts on a fresh line)."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    # a complete file ends with "\n", so its last element is empty; anything else was cut mid-write
    complete, tail = lines[:-1], lines[-1]
    records = []
    for number, line in enumerate(complete, start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as err:
            raise ResultsError(f"{path}:{number}: not a JSON object ({err.msg})") from err
        records.append(RobustnessRecord.from_row(row, f"{path}:{number}"))
    if tail and repair:
        atomic_write_bytes(path, "".join(line + "\n" for line in complete).encode())
    return records


def write_results(records: Sequence[RobustnessRecord], out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``results.json`` (list of rows) and ``results.csv`` (same rows without per-episode returns)."""
    out_dir = Path(out_dir)
    rows = [r.to_row() for r in records]
    json_path, csv_path = out_dir / RESULTS_JSON, out_dir / RESULTS_CSV
    atomic_write_bytes(json_path, (json.dumps(rows, indent=1) + "\n").encode())
    columns = [
        "run", "run_dir", "algorithm", "seed", "env_id", "perturbation", "attack_order", "attack_steps",
        "magnitude", "eps", "mass_ratio", "friction_ratio", "gravity_ratio", "episodes", "eval_seed",
        "max_episode_steps", "return_mean", "return_std", "score_mean", "score_std",
    ]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_bytes(csv_path, buf.getvalue().encode())
    return json_path, csv_path


def load_results(paths: Iterable[str | Path]) -> list[RobustnessRecord]:
    """Merge result files: ``results.json``, ``points.jsonl`` or an output directory (its points).

    A point present in several files is kept once, from the file given last.
    """
    merged: dict[tuple[Any, ...], RobustnessRecord] = {}
    for path in map(Path, paths):
        if path.is_dir():
            path = path / POINTS_FILE if (path / POINTS_FILE).exists() else path / RESULTS_JSON
        if not path.exists():
            raise ResultsError(f"{path}: no such results file")
        if path.suffix == ".jsonl":
            records = _read_points(path)
        else:
            try:
                rows = json.loads(path.read_text(encoding="utf-8"))
            except json.JSONDecodeError as err:
                raise ResultsError(f"{path}: not JSON ({err.msg} at line {err.lineno})") from err
            if not isinstance(rows, list):
                raise ResultsError(f"{path}: expected a list of records")
            records = [RobustnessRecord.from_row(row, f"{path}[{i}]") for i, row in enumerate(rows)]
        for record in records:
            merged.pop(record.key, None)
            merged[record.key] = record
    return list(merged.values())


# --------------------------------------------------------------------------- plots


def _as_records(results: Iterable[RobustnessRecord | str | Path]) -> list[RobustnessRecord]:
    items = list(results)
    paths = [r for r in items if not isinstance(r, RobustnessRecord)]
    return [r for r in items if isinstance(r, RobustnessRecord)] + load_results(paths)


def _group(records: Iterable[RobustnessRecord], key: Callable[[RobustnessRecord], Any]) -> dict[Any, list[RobustnessRecord]]:
    groups: dict[Any, list[RobustnessRecord]] = {}
    for record in records:
        groups.setdefault(key(record), []).append(record)
    return groups


def seed_curve(records: Sequence[RobustnessRecord]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(magnitudes, mean over seeds, std over seeds) of the per-seed mean normalised score.

    The curve of Figure 2: one run's records of one sweep, sorted by magnitude.
    """
    by_x = _group(records, lambda r: r.condition.magnitude)
    xs = sorted(by_x)
    per_seed = [np.array([r.score_mean for r in by_x[x]]) for x in xs]
    return np.array(xs, dtype=float), np.array([s.mean() for s in per_seed]), np.array([s.std() for s in per_seed])


def plot_robustness(results: Iterable[RobustnessRecord | str | Path], out_png: str | Path) -> Figure:
    """Normalised score against perturbation magnitude, one line per run with a half-std band.

    Figure 2 of the paper: the line is the mean over seeds, the band +-0.5 std over seeds. One
    panel per (task, sweep); results may come from several files (e.g. RAORL and ReBRAC runs).
    The mass x friction grid is left to :func:`plot_mass_friction_heatmap`.
    """
    records = [r for r in _as_records(results) if r.condition.magnitude is not None]
    if not records:
        raise ValueError("no one-factor robustness results to plot")
    panels = _group(records, lambda r: (r.env_id, r.condition.label))
    fig = Figure(figsize=(4.5 * len(panels), 3.6), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, ((env_id, label), panel) in zip(axes, sorted(panels.items())):
        for run_records in _group(panel, lambda r: r.run_dir).values():
            x, mean, std = seed_curve(run_records)
            (line,) = ax.plot(x, mean, marker="o", label=run_records[0].run)
            ax.fill_between(x, mean - 0.5 * std, mean + 0.5 * std, color=line.get_color(), alpha=0.25)
        ax.set_title(f"{env_id}: {label}")
        ax.set_xlabel("eps (x state std)" if label.split()[0] in ATTACKS else "ratio to nominal")
        ax.set_ylabel("normalised score")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.savefig(out_png, dpi=120)
    return fig


def mass_friction_grid(records: Sequence[RobustnessRecord]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mass ratios, friction ratios, grid[i, j] = mean over seeds of the score at mass i, friction j).

    Cells without results are NaN.
    """
    masses = np.array(sorted({r.condition.mass_ratio for r in records}), dtype=float)
    frictions = np.array(sorted({r.condition.friction_ratio for r in records}), dtype=float)
    grid = np.full((len(masses), len(frictions)), np.nan)
    for (m, f), cell in _group(records, lambda r: (r.condition.mass_ratio, r.condition.friction_ratio)).items():
        grid[np.searchsorted(masses, m), np.searchsorted(frictions, f)] = np.mean([r.score_mean for r in cell])
    return masses, frictions, grid


def plot_mass_friction_heatmap(results: Iterable[RobustnessRecord | str | Path], out_png: str | Path) -> Figure:
    """Mean normalised score over seeds on the mass x friction grid, one panel per (task, run)."""
    records = [r for r in _as_records(results) if r.condition.perturbation == "mass_friction"]
    if not records:
        raise ValueError("no mass_friction robustness results to plot")
    panels = _group(records, lambda r: (r.env_id, r.run_dir))
    grids = {key: mass_friction_grid(panel) for key, panel in panels.items()}
    finite = np.concatenate([g[2][np.isfinite(g[2])] for g in grids.values()])
    vmin, vmax = float(finite.min()), float(finite.max())
    fig = Figure(figsize=(4.8 * len(panels), 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (key, (masses, frictions, grid)) in zip(axes, grids.items()):
        image = ax.imshow(grid, origin="lower", cmap="viridis", vmin=vmin, vmax=vmax, aspect="auto")
        ax.set_xticks(range(len(frictions)), [f"{f:g}" for f in frictions])
        ax.set_yticks(range(len(masses)), [f"{m:g}" for m in masses])
        for (i, j), value in np.ndenumerate(grid):
            if np.isfinite(value):
                ax.text(j, i, f"{value:.0f}", ha="center", va="center", fontsize=7, color="w")
        ax.set_xlabel("friction ratio")
        ax.set_ylabel("mass ratio")
        ax.set_title(f"{key[0]}: {panels[key][0].run}")
    fig.colorbar(image, ax=list(axes), label="normalised score")
    fig.savefig(out_png, dpi=120)
    return fig


# --------------------------------------------------------------------------- command line


@dataclass(frozen=True)
class RobustnessArgs(RobustnessGrid):
    """Evaluate trained runs under observation attacks or changed dynamics; write results and plots."""

    runs: tyro.conf.Positional[tuple[Path, ...]]
    """One or more run directories written by `raorl train`."""
    out: Path = Path("results/robustness")
    """Directory for results (JSON, CSV) and plots; a rerun computes only missing points."""
    workers: int = 1
    """Parallel worker processes."""


def run_robustness_cli(args: RobustnessArgs) -> Iterator[str]:
    """``raorl robustness``: evaluate the runs, write results and a plot, yield the lines to print.

    The plot covers every point in the output directory, so sweeps of several invocations (e.g.
    a RAORL run and a ReBRAC run evaluated one after the other) end up in one figure.
    """
    agents = [agent for run_dir in args.runs for agent in load_agents(run_dir)]
    records = evaluate_robustness(agents, **args.evaluate_kwargs(), out_dir=args.out, workers=args.workers,
                                  loader=load_agent)
    out = Path(args.out)
    for run_records in _group(records, lambda r: r.run_dir).values():
        n_seeds = len({r.seed for r in run_records})
        yield f"{run_records[0].run} ({run_records[0].condition.label}, {n_seeds} seed(s)):"
        for condition, cell in _group(run_records, lambda r: r.condition).items():
            scores = np.array([r.score_mean for r in cell])
            where = (f"mass {condition.mass_ratio:g} friction {condition.friction_ratio:g}"
                     if condition.magnitude is None else f"{condition.magnitude:g}")
            yield f"  {where}: normalised score {scores.mean():.1f} ± {scores.std():.1f} over seeds"
    if args.dynamics == "mass_friction":
        png = out / "mass_friction.png"
        plot_mass_friction_heatmap([out], png)
    else:
        png = out / "robustness.png"
        plot_robustness([out], png)
    yield f"results: {out / RESULTS_JSON}, {out / RESULTS_CSV}"
    yield f"plot: {png}"
