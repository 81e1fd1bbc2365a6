"""A run directory's config.json: what a run records at its start, so that a later eval, export, attack, report or
resume needs neither the dataset nor today's configs/.

Training writes config.json when it starts and again only when a resume extends the run to more steps
(raorl.train); ``raorl upgrade`` completes an earlier run's (raorl.runs.upgrade). A sweep's DONE repeats its
``train`` block (:func:`train_record`).
"""

from __future__ import annotations

import platform
from typing import Any

import gymnasium as gym
import jax

from raorl import algos
from raorl.commands.train import TrainConfig
from raorl.data import TransitionDataset
from raorl.machine import cpu_record
from raorl.validation import jsonable


def _versions() -> dict[str, str]:
    import flax
    import optax

    return {"jax": jax.__version__, "flax": flax.__version__, "optax": optax.__version__,
            "gymnasium": gym.__version__, "python": platform.python_version(), "machine": platform.platform(),
            **cpu_record()}


def train_record(cfg: TrainConfig) -> dict[str, Any]:
    """The TrainConfig as JSON (config.json's and a sweep's DONE ``train``), without where and how it runs."""
    return {k: v for k, v in jsonable(cfg).items() if k not in ("out", "resume")}


def run_record(cfg: TrainConfig, acfg: Any, ds: TransitionDataset) -> dict[str, Any]:
    """config.json: everything a later eval, export or attack needs, without the dataset or configs/.

    ``algo`` is the resolved algorithm config (what :func:`raorl.runs.load.load_run` rebuilds from); the raw-unit
    state statistics let the attacks scale their ball without reloading the dataset.
    """
    return {"train": train_record(cfg), "profile": algos.resolve_profile(cfg.profile, ds.spec, cfg.steps),
            "algo": jsonable(acfg), "dataset": ds.name, "env_id": ds.env_id,
            "ref_min_score": ds.ref_min_score, "ref_max_score": ds.ref_max_score,
            "obs_dim": int(ds.observations.shape[1]), "act_dim": int(ds.actions.shape[1]),
            "obs_mean": ds.stats.obs_mean.tolist(), "obs_std": ds.stats.obs_std.tolist(),
            "state_diff": ds.stats.state_diff.tolist(), "data": data_record(ds), "versions": _versions()}


def data_record(ds: TransitionDataset) -> dict[str, Any]:
    """config.json's ``data``: the training data's size and own level (TransitionDataset.data_level), which the
    report sets each result against (a base algorithm that ends below its data has not learned)."""
    return {"transitions": ds.stats.n_transitions, "episodes": ds.stats.n_episodes,
            "return_mean": ds.stats.return_mean, "level": ds.data_level}
