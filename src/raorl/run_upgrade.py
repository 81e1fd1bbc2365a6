"""Bring run directories written before agent files existed to the self-contained layout (``raorl upgrade``).

Earlier runs committed ``actor_seed<k>.safetensors`` (float32 actor parameters only) and a
config.json without the observation mean, and evaluation needed the git-ignored training state.
An upgraded run's config.json gains the observation mean (and loses the machine path of its output
directory); then :func:`raorl.run_files.read_agent` reads it without the training state. Where
that state is still on disk, agent files are written from it (with the critic unless
``critic=False``) and the old actor files are removed; otherwise the old actor files are kept as
they are (no new weight files in the repository's history), so such runs can be evaluated,
exported and attacked with random noise or changed dynamics, but not with the min-Q attack.

The observation mean comes from the dataset the run names (it must be loadable). For the
algorithms that normalise states (TD3+BC, IQL) the networks see it, so where the dataset on disk
is a rebuild that differs slightly from the training data, re-evaluation differs slightly too;
CORL's ReBRAC does not normalise, and its runs re-evaluate exactly. What was done is recorded in
config.json under ``upgraded``.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

from raorl.checkpoint import atomic_write_bytes
from raorl.commands.train import WeightsDtype
from raorl.run_files import legacy_actor_path

MAX_STD_MISMATCH = 0.1
"""Largest relative difference of the state std between the dataset on disk and the run's record that
still counts as the same dataset: a rebuild on another machine or MuJoCo version gives statistically
equal but not bit-equal rollouts (measured: up to 5.6% on halfcheetah-medium-replay, 0 on hopper)."""


def find_old_runs(paths: tuple[Path, ...]) -> list[Path]:
    """Run directories (config.json with a train block) under ``paths`` whose config.json lacks the observation
    mean: the earlier layout. A run written in the new layout is never touched, even unfinished."""
    found = []
    for root in paths:
        for cfg in sorted([root / "config.json"] if (root / "config.json").exists() else root.rglob("config.json")):
            record = json.loads(cfg.read_text())
            if isinstance(record, dict) and "train" in record and "obs_mean" not in record:
                found.append(cfg.parent)
    return found


def upgrade_run(run_dir: Path, dtype: WeightsDtype = "float32", critic: bool = True) -> str:
    """Complete one old run's config.json, and write agent files where the training state allows; returns what was done."""
    from raorl.train import STATE_FILE, load_checkpoint, read_run_config, save_agents

    config, _, _ = read_run_config(run_dir)
    t = config["train"]
    seeds = list(range(t["seed"], t["seed"] + t["seeds"]))
    mean_note = "recorded at training" if "obs_mean" in config else (
        "computed from the dataset as rebuilt at upgrade time, which may differ slightly from the training data")
    config["obs_mean"] = _dataset_mean(config, run_dir).tolist()
    config["train"] = {k: v for k, v in t.items() if k not in ("out", "resume")}
    from_state = (run_dir / "checkpoint" / STATE_FILE).exists()
    if from_state:
        save_agents(run_dir, load_checkpoint(run_dir)[0], seeds[0], dtype, critic)
        weights = f"agent files from checkpoint/state.msgpack ({dtype}, {'with' if critic else 'without'} critic)"
    else:
        for seed in seeds:
            if not legacy_actor_path(run_dir, seed).exists():
                raise FileNotFoundError(f"{legacy_actor_path(run_dir, seed)}: no such file, and no training state "
                                        f"to upgrade {run_dir} from")
        weights = "actor_seed*.safetensors kept (float32 actor only)"
    config["upgraded"] = {"weights": weights, "obs_mean": mean_note}
    atomic_write_bytes(run_dir / "config.json", json.dumps(config, indent=1).encode())
    if from_state:  # last, so that a run stopped half-way still has what the next upgrade reads
        for seed in seeds:
            legacy_actor_path(run_dir, seed).unlink(missing_ok=True)
    return f"{run_dir}: {weights}"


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
