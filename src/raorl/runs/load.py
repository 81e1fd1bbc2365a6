"""Reading a run directory back: config.json (:func:`read_run_config`), the agent files as one state of every seed
(:func:`load_run`, what eval, export and the attacks use), the rows of metrics.jsonl (:func:`read_metrics`), and
the training state in checkpoint/ (:func:`load_checkpoint`, which only a run not yet cleaned has).

Everything is rebuilt from what config.json recorded, never from today's configs/.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax.traverse_util import flatten_dict

from raorl import algos
from raorl.checkpoint import load_state
from raorl.jsonl import read_rows
from raorl.runs.files import agent_path, legacy_actor_path, read_agent, slice_seed

STATE_FILE = "state.msgpack"
"""checkpoint/'s training state: every seed's state, the sampling keys and the step in one atomic file, written by
the training loop after each evaluation (raorl.train) and read back by a resume."""


def read_metrics(path: Path) -> list[dict[str, Any]]:
    """The rows of a metrics.jsonl; a cut last line follows the last checkpoint (rows are appended before it is
    saved), so dropping it loses nothing the resume does not recompute."""
    return [row for _, row in read_rows(path)[0]]


@dataclass
class TrainedRun:
    """A run loaded from its committed files, for evaluation, robustness or export."""

    run_dir: Path
    config: dict[str, Any]
    algo: ModuleType
    acfg: Any
    states: Any
    """Every seed's agent state (leading seed axis); only actor, critic and obs_mean/obs_std are real."""
    step: int
    has_critic: bool
    """Whether the agent files hold the critic (the min-Q attack needs it)."""

    @property
    def seeds(self) -> list[int]:
        first = self.config["train"]["seed"]
        return list(range(first, first + self.config["train"]["seeds"]))

    def state(self, k: int) -> Any:
        return slice_seed(self.states, k)


def read_run_config(run_dir: str | Path) -> tuple[dict[str, Any], ModuleType, Any]:
    """(config.json, algorithm module, its Config as the run resolved it): never today's configs/."""
    path = Path(run_dir) / "config.json"
    if not Path(run_dir).exists():
        raise FileNotFoundError(f"run directory {run_dir}: no such file or directory")
    if not path.exists():
        raise FileNotFoundError(f"{run_dir} is not a raorl run directory: config.json is missing")
    try:
        config = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err.msg})") from err
    for key in ("train", "algo", "obs_dim", "act_dim", "env_id"):
        if key not in config:
            raise ValueError(f"{path}: field {key!r} is missing")
    name = config["train"].get("algo")
    if name not in algos.ALGOS:
        raise ValueError(f"{path}: field train.algo is {name!r}; known: {', '.join(algos.ALGOS)}")
    return config, algos.ALGOS[name], algos.config_from_record(name, config["algo"], where=f"{path} algo")


def _template(algo: ModuleType, acfg: Any, obs_dim: int, act_dim: int, n: int) -> Any:
    zeros = np.zeros(obs_dim, np.float32)
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(n))
    shapes = jax.eval_shape(jax.vmap(lambda k: algo.init(k, obs_dim, act_dim, acfg, zeros, zeros + 1, zeros,
                                                         (zeros, zeros))), keys)
    return jax.tree_util.tree_map(lambda s: np.zeros(s.shape, s.dtype), shapes), keys


def load_run(run_dir: str | Path) -> TrainedRun:
    """A run from its config.json and agent files alone (the git-ignored training state is not read)."""
    run_dir = Path(run_dir)
    config, algo, acfg = read_run_config(run_dir)
    t = config["train"]
    seeds = list(range(t["seed"], t["seed"] + t["seeds"]))
    template, _ = _template(algo, acfg, config["obs_dim"], config["act_dim"], len(seeds))
    per_seed, has_critic = [], True
    for k, seed in enumerate(seeds):
        w = read_agent(run_dir, seed, config, acfg.normalize_states)
        path = agent_path(run_dir, seed) if agent_path(run_dir, seed).exists() else legacy_actor_path(run_dir, seed)
        base = slice_seed(template, k)
        _check_shapes(path, "actor", w.actor, base.actor)
        critic = base.critic
        if w.critic is None:
            has_critic = False
        else:
            _check_shapes(path, "critic", w.critic, base.critic)
            critic = w.critic
        per_seed.append(base.replace(actor=w.actor, critic=critic, obs_mean=w.obs_mean, obs_std=w.obs_std))
    states = jax.tree_util.tree_map(lambda *xs: np.stack(xs), *per_seed)
    metrics = read_metrics(run_dir / "metrics.jsonl")
    step = max((int(r["step"]) for r in metrics), default=int(t["steps"]))
    return TrainedRun(run_dir, config, algo, acfg, states, step, has_critic)


def _check_shapes(path: Path, name: str, got: Any, want: Any) -> None:
    g, w = ({"/".join(k): np.shape(v) for k, v in flatten_dict(t).items()} for t in (got, want))
    if g != w:
        bad = sorted(set(g) ^ set(w)) or [k for k in w if g[k] != w[k]]
        raise ValueError(f"{path}: field {name}/{bad[0]} does not match the network config.json describes "
                         f"(shape {g.get(bad[0])}, expected {w.get(bad[0])})")


def load_checkpoint(run_dir: str | Path) -> tuple[Any, jax.Array, int]:
    """The full training state of a run (states, sampling keys, step) from checkpoint/, for resuming."""
    run_dir = Path(run_dir)
    config, algo, acfg = read_run_config(run_dir)
    ckpt = run_dir / "checkpoint" / STATE_FILE
    if not ckpt.exists():
        raise FileNotFoundError(f"{ckpt}: no training state (only a run that has not been cleaned has one)")
    template, keys = _template(algo, acfg, config["obs_dim"], config["act_dim"], config["train"]["seeds"])
    states, keys, step = load_state(ckpt, (template, keys, np.int64(0)))
    return states, keys, int(step)
