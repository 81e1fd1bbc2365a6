"""Bring run directories of earlier layouts to the current one (``raorl upgrade``).

Earlier runs committed ``actor_seed<k>.safetensors`` (float32 actor parameters only) and a
config.json without the observation mean, and evaluation needed the git-ignored training state.
An upgraded run's config.json gains the observation mean (and loses the machine path of its output
directory); then :func:`raorl.runs.files.read_agent` reads it without the training state. Where
that state is still on disk, agent files are written from it (with the critic unless
``critic=False``) and the old actor files are removed; otherwise the old actor files are kept as
they are (no new weight files in the repository's history), so such runs can be evaluated,
exported and attacked with random noise or changed dynamics, but not with the min-Q attack.

The observation mean comes from the dataset the run names (it must be loadable). For the
algorithms that normalise states (TD3+BC, IQL) the networks see it, so where the dataset on disk
is a rebuild that differs slightly from the training data, re-evaluation differs slightly too;
CORL's ReBRAC does not normalise, and its runs re-evaluate exactly.

Runs written before config.json recorded the training data's size and own level (``data``, see
:func:`raorl.runs.record.data_record`) gain it from the same dataset, so that the report can say where a
base algorithm ended below its data. What was done is recorded in config.json under ``upgraded``.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np

from raorl.checkpoint import atomic_write_bytes
from raorl.commands.train import WeightsDtype
from raorl.data import load
from raorl.runs.files import legacy_actor_path, save_agents
from raorl.runs.load import STATE_FILE, load_checkpoint, read_run_config
from raorl.runs.record import data_record

MAX_STD_MISMATCH = 0.1
"""Largest relative difference of the state std between the dataset on disk and the run's record that
still counts as the same dataset: a rebuild on another machine or MuJoCo version gives statistically
equal but not bit-equal rollouts (measured: up to 5.6% on halfcheetah-medium-replay, 0 on hopper)."""


def find_old_runs(paths: tuple[Path, ...]) -> list[Path]:
    """Run directories (config.json with a train block) under ``paths`` whose config.json lacks the observation
    mean (the earlier layout) or the data record (``data``, written since the report sets results against the
    data's own level). Nothing else of a run in the current layout is touched, even unfinished: training never
    rewrites config.json after its start."""
    found = []
    for root in paths:
        for cfg in sorted([root / "config.json"] if (root / "config.json").exists() else root.rglob("config.json")):
            record = json.loads(cfg.read_text())
            if isinstance(record, dict) and "train" in record and not {"obs_mean", "data"} <= record.keys():
                found.append(cfg.parent)
    return found


def upgrade_run(run_dir: Path, dtype: WeightsDtype = "float32", critic: bool = True) -> str:
    """Complete one run's config.json (observation mean, data record), and for the earlier layout write agent
    files where the training state allows; returns what was done."""
    config, _, _ = read_run_config(run_dir)
    if {"obs_mean", "data"} <= config.keys():
        return f"{run_dir}: nothing to upgrade"  # no dataset load for a run in the current layout
    upgraded = dict(config.get("upgraded", {}))
    done = []
    from_state = False
    mean, data, rel = _dataset_facts(config, run_dir)
    if "obs_mean" not in config:
        weights, from_state = _agent_files(run_dir, config, dtype, critic)
        config["obs_mean"] = mean.tolist()
        upgraded |= {"weights": weights, "obs_mean": "computed from the dataset as rebuilt at upgrade time, which "
                     "may differ slightly from the training data"}
        done.append(weights)
    if "data" not in config:
        config["data"] = data
        upgraded["data"] = ("computed from the dataset at upgrade time, " + (
            "whose state std equals the run's obs_std (the training data)" if rel == 0.0 else
            f"a rebuild whose state std differs from the run's obs_std by up to {100 * rel:.2g}%"))
        done.append(f"data level {config['data']['level']} from the dataset")
    config["train"] = {k: v for k, v in config["train"].items() if k not in ("out", "resume")}
    config["upgraded"] = upgraded
    atomic_write_bytes(run_dir / "config.json", json.dumps(config, indent=1).encode())
    if from_state:  # last, so that a run stopped half-way still has what the next upgrade reads
        t = config["train"]
        for seed in range(t["seed"], t["seed"] + t["seeds"]):
            legacy_actor_path(run_dir, seed).unlink(missing_ok=True)
    return f"{run_dir}: {'; '.join(done)}"


def _agent_files(run_dir: Path, config: dict, dtype: WeightsDtype, critic: bool) -> tuple[str, bool]:
    """Agent files of an earlier-layout run from its training state, if still on disk: (what was done, from the state)."""
    t = config["train"]
    seeds = list(range(t["seed"], t["seed"] + t["seeds"]))
    if (run_dir / "checkpoint" / STATE_FILE).exists():
        save_agents(run_dir, load_checkpoint(run_dir)[0], seeds[0], dtype, critic)
        return f"agent files from checkpoint/state.msgpack ({dtype}, {'with' if critic else 'without'} critic)", True
    for seed in seeds:
        if not legacy_actor_path(run_dir, seed).exists():
            raise FileNotFoundError(f"{legacy_actor_path(run_dir, seed)}: no such file, and no training state "
                                    f"to upgrade {run_dir} from")
    return "actor_seed*.safetensors kept (float32 actor only)", False


def _dataset_facts(config: dict, run_dir: Path) -> tuple[np.ndarray, dict, float]:
    """(observation mean, data record, largest relative difference of its state std from the run's) of the
    dataset a run names, checked to be the one it was trained on."""
    try:
        mean, std, data = _dataset_summary(config["dataset"])
    except Exception as err:  # noqa: BLE001 - the reason is passed on with the run it concerns
        raise ValueError(f"{run_dir}: config.json lacks what raorl upgrade adds and dataset "
                         f"{config['dataset']!r} cannot be loaded to compute it ({err})") from err
    rel = float(np.max(np.abs(std - np.asarray(config["obs_std"])) / np.asarray(config["obs_std"])))
    if rel > MAX_STD_MISMATCH:
        raise ValueError(f"{run_dir}: dataset {config['dataset']!r} on disk is not the one the run was trained on "
                         f"(its state std differs from config.json's obs_std by up to {100 * rel:.2g}%)")
    return mean, data, rel


@functools.cache
def _dataset_summary(name: str) -> tuple[np.ndarray, np.ndarray, dict]:
    """(obs_mean, obs_std, config.json's data record) of a dataset, loaded once per upgrade process (the seeds
    and methods of a sweep share it)."""
    ds = load(name)
    return ds.stats.obs_mean.astype(np.float32), ds.stats.obs_std.astype(np.float32), data_record(ds)
