"""A run directory's agent files: one ``agent_seed<k>.safetensors`` per seed, the committed weights of a run.

A run directory is self-contained: ``config.json`` holds the resolved algorithm config and the
dataset statistics, and each agent file holds what evaluation, export and the observation attacks
need of one seed: the actor, the online critic ensemble (optional: the min-Q attack needs it, and
it is twice the actor's size) and the observation transform (``obs/mean``, ``obs/std``) the
networks were trained with. The training state in ``checkpoint/`` (optimiser moments, targets,
PRNG keys) is only for resuming and is not committed.

Weights are stored in float16 by default (half the size of float32). Every evaluation during
training scores the weights *as stored* (:func:`as_stored`), so re-evaluating the committed file
with the same evaluation seed reproduces the logged score exactly; the optimisation itself runs
and resumes in float32. The observation transform is always float32.

Training holds every seed of a run in one state with a leading seed axis (:func:`slice_seed` takes one);
:func:`save_agents` splits it into the agent files.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np
from flax.traverse_util import flatten_dict, unflatten_dict
from safetensors import SafetensorError, safe_open
from safetensors.numpy import load_file, save

from raorl.checkpoint import atomic_write_bytes, canonical_header, load_params
from raorl.commands.train import WeightsDtype

FORMAT = "raorl-agent-1"
"""Written into every agent file's metadata; readers reject other formats by name."""


def slice_seed(tree: Any, k: int) -> Any:
    """Seed ``k``'s part of a tree whose leaves carry every seed on their leading axis."""
    return jax.tree_util.tree_map(lambda x: x[k], tree)


def agent_path(run_dir: str | Path, seed: int | str) -> Path:
    return Path(run_dir) / f"agent_seed{seed}.safetensors"


def legacy_actor_path(run_dir: str | Path, seed: int | str) -> Path:
    """The earlier layout's weights file: float32 actor parameters only (no critic, no observation transform)."""
    return Path(run_dir) / f"actor_seed{seed}.safetensors"


def agent_files(run_dir: str | Path) -> list[Path]:
    """Every seed's weights file in ``run_dir``, either layout, sorted."""
    run_dir = Path(run_dir)
    return sorted([*run_dir.glob(agent_path("", "*").name), *run_dir.glob(legacy_actor_path("", "*").name)])


def read_agent(run_dir: str | Path, seed: int, config: dict[str, Any], normalize_states: bool) -> AgentWeights:
    """One seed's committed weights: its agent file, or the earlier layout's actor file.

    An earlier-layout run is readable once ``raorl upgrade`` has written the observation mean into
    its config.json; the transform is then (obs_mean, obs_std) of config.json when the algorithm
    normalised states, else the identity.
    """
    path = agent_path(run_dir, seed)
    if path.exists():
        return load_agent(path)
    legacy = legacy_actor_path(run_dir, seed)
    if not legacy.exists():
        raise FileNotFoundError(f"{path}: no such agent file (the run has not finished; `raorl train --resume` "
                                f"continues it)")
    if "obs_mean" not in config:
        raise ValueError(f"{run_dir}: earlier layout ({legacy.name}) without obs_mean in config.json; "
                         f"`raorl upgrade {run_dir}` adds it")
    dim = int(config["obs_dim"])
    mean, std = ((np.asarray(config["obs_mean"], np.float32), np.asarray(config["obs_std"], np.float32))
                 if normalize_states else (np.zeros(dim, np.float32), np.ones(dim, np.float32)))
    try:
        actor = load_params(legacy)
    except (SafetensorError, OSError) as err:
        raise ValueError(f"{legacy}: not a safetensors file ({err})") from err
    return AgentWeights(actor=actor, critic=None, obs_mean=mean, obs_std=std, dtype="float32")


def as_stored(params: Any, dtype: WeightsDtype) -> Any:
    """``params`` rounded through ``dtype`` and back to float32: the values an agent file holds."""
    if dtype == "float32":
        return params
    return jax.tree_util.tree_map(lambda x: x.astype(dtype).astype(np.float32), params)


def stored_actors(states: Any, dtype: WeightsDtype) -> Any:
    """The states with the actor rounded as the agent files store it; evaluation reads nothing else of the state,
    so the critic is left alone."""
    return states.replace(actor=as_stored(states.actor, dtype))


@dataclass(frozen=True)
class AgentWeights:
    """One seed's committed networks (nested flax variable dicts of numpy arrays)."""

    actor: dict[str, Any]
    critic: dict[str, Any] | None
    """None when the run did not commit its critic (``save_critic=False``)."""
    obs_mean: np.ndarray
    obs_std: np.ndarray
    dtype: WeightsDtype


def save_agent(path: str | Path, weights: AgentWeights) -> None:
    """Write one seed's agent file (atomic; sorted header, so equal weights give equal bytes)."""
    np_dtype = np.dtype(weights.dtype)
    nets = {"actor": weights.actor} | ({} if weights.critic is None else {"critic": weights.critic})
    flat = {"/".join(k): np.array(v, dtype=np_dtype, order="C") for k, v in flatten_dict(jax.device_get(nets)).items()}
    flat["obs/mean"] = np.array(weights.obs_mean, np.float32)
    flat["obs/std"] = np.array(weights.obs_std, np.float32)
    meta = {"format": FORMAT, "dtype": weights.dtype, "critic": str(weights.critic is not None).lower()}
    atomic_write_bytes(path, canonical_header(save(flat, metadata=meta)))


def load_agent(path: str | Path) -> AgentWeights:
    """Read an agent file; a missing, corrupt or foreign file is a one-line error naming it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such agent file")
    try:
        flat = load_file(str(path))
        with safe_open(str(path), framework="numpy") as f:
            meta = f.metadata() or {}
    except (SafetensorError, ValueError, OSError) as err:
        raise ValueError(f"{path}: not a safetensors file ({err})") from err
    if meta.get("format") != FORMAT:
        raise ValueError(f"{path}: field __metadata__.format is {meta.get('format')!r}, expected {FORMAT!r}")
    for key in ("obs/mean", "obs/std"):
        if key not in flat:
            raise ValueError(f"{path}: field {key!r} is missing")
    nested = unflatten_dict({tuple(k.split("/")): v.astype(np.float32) for k, v in flat.items()})
    if "actor" not in nested:
        raise ValueError(f"{path}: field 'actor' is missing")
    return AgentWeights(actor=nested["actor"], critic=nested.get("critic"), obs_mean=flat["obs/mean"],
                        obs_std=flat["obs/std"], dtype=meta.get("dtype", "float32"))


def save_agents(run_dir: Path, states: Any, first_seed: int, dtype: WeightsDtype, save_critic: bool) -> None:
    """One agent file per seed of ``states`` (leading seed axis): actor, critic (if ``save_critic``), obs transform."""
    for k in range(jax.tree_util.tree_leaves(states.actor)[0].shape[0]):
        s = slice_seed(states, k)
        save_agent(agent_path(run_dir, first_seed + k), AgentWeights(
            actor=s.actor, critic=s.critic if save_critic else None, obs_mean=np.asarray(s.obs_mean),
            obs_std=np.asarray(s.obs_std), dtype=dtype))
