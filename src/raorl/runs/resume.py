"""Resuming a run directory: whether a TrainConfig continues the run config.json records (``raorl train --resume``).

A resume must repeat the saved run's flags (:data:`RESUME_FIELDS`), and those flags must still resolve, through
today's configs/ and dataset, to the algorithm config and data config.json recorded; a run may be extended to
more steps where no schedule depends on the total.
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Any

from raorl import algos
from raorl.commands.train import TrainConfig
from raorl.data import TransitionDataset
from raorl.runs.record import data_record
from raorl.validation import jsonable


def first_difference(saved: Any, now: Any, path: str) -> str | None:
    """The first field (dotted path) where ``now`` differs from ``saved``, described, or None; fields the saved
    record lacks (added to the configs since) are not differences."""
    if isinstance(saved, dict) and isinstance(now, dict):
        for key in saved:
            if key in now and (diff := first_difference(saved[key], now[key], f"{path}.{key}")) is not None:
                return diff
        return None
    return None if saved == now else f"{path} was {saved!r} when the run started, now {now!r}"


RESUME_FIELDS: tuple[str, ...] = ("dataset", "task", "algo", "adversary", "alpha", "eps", "eps_unit", "steps", "seeds", "seed",
                                  "batch_size", "eval_every", "eval_episodes", "set", "weights_dtype", "save_critic")
"""The TrainConfig fields a resume must repeat; ``steps`` may grow where the algorithm's schedule allows, and
``profile`` must resolve to the saved run's (:func:`check_resume`)."""


def check_resume(record: dict[str, Any], cfg: TrainConfig, acfg: Any, ds: TransitionDataset, algo: ModuleType,
                 run_dir: Path) -> int | None:
    """Refuse a resume that would continue another run than config.json's ``record``, naming the field; returns the
    saved number of steps when ``cfg`` extends the run to more (None when it continues it as it was).

    More steps continue the run only where no schedule depends on the total (``algo.SCHEDULE_USES_TOTAL_STEPS``):
    then the extended run equals one trained to the larger number from the start.
    """
    saved = record["train"]
    extended_from = None
    for key in RESUME_FIELDS:
        before = saved.get(key, jsonable(getattr(TrainConfig, key)))
        now = jsonable(getattr(cfg, key))
        if key == "steps" and now > before:
            if algo.SCHEDULE_USES_TOTAL_STEPS:
                raise ValueError(f"--resume: steps: {cfg.algo}'s learning-rate schedule was set for the saved run's "
                                 f"{before} updates, so {now} would not be that run continued; train a new run with "
                                 f"--steps {now} and another --out")
            extended_from = before
        elif now != before:
            hint = " (a run can be extended to more steps, not cut to fewer)" if key == "steps" else ""
            raise ValueError(f"--resume: {key} differs from the saved run ({before!r}){hint}")
    profile = algos.resolve_profile(cfg.profile, ds.spec, cfg.steps)
    if "profile" in record and profile != record["profile"]:
        raise ValueError(f"--resume: profile: {cfg.profile} means {profile} at {cfg.steps} updates, but the saved run "
                         f"trained with {record['profile']}; pass --profile {record['profile']} to continue it")
    # the same flags resolve through today's configs/ and dataset: an edited YAML or a rebuilt dataset
    # would continue another run than the one config.json describes
    algo_now = jsonable(acfg)
    if extended_from is not None:
        algo_now = {**algo_now, "total_steps": record.get("algo", {}).get("total_steps", algo_now["total_steps"])}
    for block, now_block in (("algo", algo_now), ("data", data_record(ds))):
        diff = first_difference(record.get(block, {}), now_block, block)
        if diff is not None:
            raise ValueError(f"--resume: {run_dir / 'config.json'}: {diff}; start a new run with another --out")
    return extended_from
