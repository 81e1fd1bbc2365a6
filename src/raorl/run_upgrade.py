"""Bring run directories written before agent files existed to the self-contained layout (``raorl upgrade``).

Earlier runs committed ``actor_seed<k>.safetensors`` (float32 actor parameters only) and a
config.json without the observation mean; evaluation needed the git-ignored training state. An
upgraded run holds ``agent_seed<k>.safetensors`` (:mod:`raorl.run_files`) and a config.json with
the mean, and no longer carries the machine path of its output directory.

Where the training state is still on disk the agent files come from it (with the critic unless
``critic=False``); otherwise from the old actor files, which hold no critic, so such runs can be
evaluated, exported and attacked with random noise or changed dynamics, but not with the min-Q
attack. The observation transform comes from the dataset the run names (it must be loadable) when
the algorithm normalised states, else it is the identity. The default dtype float32 is lossless:
the upgraded files give the very scores the run logged. What was done is recorded in config.json
under ``upgraded``.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro

from raorl.checkpoint import atomic_write_bytes, load_params
from raorl.run_files import AgentWeights, WeightsDtype, agent_path, save_agent

OLD_ACTOR_FILE = "actor_seed{seed}.safetensors"
MAX_STD_MISMATCH = 0.1
"""Largest relative difference of the state std between the dataset on disk and the run's record that
still counts as the same dataset: a rebuild on another machine or MuJoCo version gives statistically
equal but not bit-equal rollouts (measured: up to 5.6% on halfcheetah-medium-replay, 0 on hopper)."""


@dataclass(frozen=True)
class UpgradeArgs:
    """Convert run directories of the old layout (actor_seed*.safetensors) to self-contained agent files."""

    runs: tyro.conf.Positional[tuple[Path, ...]]
    """Run directories, or folders searched for run directories (any depth)."""
    weights_dtype: WeightsDtype = "float32"
    """Precision of the agent files; float32 reproduces the logged scores exactly, float16 halves the size."""
    critic: bool = True
    """Keep the critic where the training state still holds it."""


def find_old_runs(paths: tuple[Path, ...]) -> list[Path]:
    """Run directories (config.json with a train block) under ``paths`` still in the old layout: an old actor
    file, or a config.json without the observation mean."""
    found = []
    for root in paths:
        for cfg in sorted([root / "config.json"] if (root / "config.json").exists() else root.rglob("config.json")):
            run = cfg.parent
            record = json.loads(cfg.read_text())
            if not isinstance(record, dict) or "train" not in record:
                continue
            seed = record["train"]["seed"]
            old = (run / OLD_ACTOR_FILE.format(seed=seed)).exists()
            # a run written in the new layout (it records obs_mean) is never touched, even unfinished
            if old or "obs_mean" not in record:
                found.append(run)
    return found


def upgrade_run(run_dir: Path, dtype: WeightsDtype = "float32", critic: bool = True) -> str:
    """Write the agent files and the completed config.json of one old run; returns what was done."""
    from raorl.train import STATE_FILE, load_checkpoint, read_run_config, slice_seed

    config, _, acfg = read_run_config(run_dir)
    t = config["train"]
    seeds = list(range(t["seed"], t["seed"] + t["seeds"]))
    mean_note = "recorded at training" if "obs_mean" in config else (
        "computed from the dataset as rebuilt at upgrade time, which may differ slightly from the training data")
    data_mean = _dataset_mean(config, run_dir)
    dim = int(config["obs_dim"])
    # the transform the networks saw: the dataset's statistics, or the identity (CORL's ReBRAC)
    mean, std = ((data_mean, np.asarray(config["obs_std"], np.float32)) if acfg.normalize_states
                 else (np.zeros(dim, np.float32), np.ones(dim, np.float32)))
    if (run_dir / "checkpoint" / STATE_FILE).exists():
        states, _, _ = load_checkpoint(run_dir)
        source = "checkpoint/state.msgpack"
        for k, seed in enumerate(seeds):
            s = slice_seed(states, k)
            save_agent(agent_path(run_dir, seed), AgentWeights(
                actor=s.actor, critic=s.critic if critic else None, obs_mean=np.asarray(s.obs_mean),
                obs_std=np.asarray(s.obs_std), dtype=dtype))
        kept_critic = critic
    else:
        source = "actor_seed*.safetensors (float32 actor only)"
        for seed in seeds:
            old = run_dir / OLD_ACTOR_FILE.format(seed=seed)
            if not old.exists():
                raise FileNotFoundError(f"{old}: no such file, and no training state to upgrade {run_dir} from")
            save_agent(agent_path(run_dir, seed), AgentWeights(actor=load_params(old), critic=None, obs_mean=mean,
                                                               obs_std=std, dtype=dtype))
        kept_critic = False
    config["train"] = {k: v for k, v in t.items() if k not in ("out", "resume")}
    config["obs_mean"] = data_mean.tolist()
    config["upgraded"] = {"from": source, "weights_dtype": dtype, "critic": kept_critic,
                          "obs_mean": mean_note}
    atomic_write_bytes(run_dir / "config.json", json.dumps(config, indent=1).encode())
    # last, so that a run stopped half-way still has what the next upgrade reads
    for seed in seeds:
        (run_dir / OLD_ACTOR_FILE.format(seed=seed)).unlink(missing_ok=True)
    return f"{run_dir}: agent files from {source} ({dtype}, {'with' if kept_critic else 'without'} critic)"


def _dataset_mean(config: dict, run_dir: Path) -> np.ndarray:
    if "obs_mean" in config:
        return np.asarray(config["obs_mean"], np.float32)
    try:
        mean, std = _dataset_moments(config["dataset"])
    except Exception as err:  # noqa: BLE001 - the reason is passed on with the run it concerns
        raise ValueError(f"{run_dir}: the observation mean is not in config.json and dataset "
                         f"{config['dataset']!r} cannot be loaded to compute it ({err})") from err
    rel = float(np.max(np.abs(std - np.asarray(config["obs_std"])) / np.asarray(config["obs_std"])))
    if rel > MAX_STD_MISMATCH:
        raise ValueError(f"{run_dir}: dataset {config['dataset']!r} on disk is not the one the run was trained on "
                         f"(its state std differs from config.json's obs_std by up to {rel:.1%})")
    return mean


@functools.cache
def _dataset_moments(name: str) -> tuple[np.ndarray, np.ndarray]:
    """(obs_mean, obs_std) of a dataset, loaded once per upgrade process (the seeds of a sweep share it)."""
    from raorl.data import load

    stats = load(name).stats
    return stats.obs_mean.astype(np.float32), stats.obs_std.astype(np.float32)
