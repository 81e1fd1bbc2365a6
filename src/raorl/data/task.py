"""One's own data named with its task: the Gymnasium environment it comes from and, optionally, the reference
returns of D4RL's normalised score (``raorl train`` / ``raorl data info`` --env-id, --ref-min-score,
--ref-max-score), for a file of any name."""

from __future__ import annotations

import dataclasses

import gymnasium as gym

from raorl.commands.train import TaskFlags
from raorl.data.dataset import DatasetError, TransitionDataset

RETURN_REF: tuple[float, float] = (0.0, 100.0)
"""References under which the normalised score 100 * (R - min) / (max - min) is the return R itself."""

TASK_HINT = ("add --env-id <Gymnasium id, e.g. Hopper-v5> (and --ref-min-score/--ref-max-score for D4RL-normalised "
             "scores); a file of its own names it in its metadata (docs/datasets.md)")


def with_task(ds: TransitionDataset, flags: TaskFlags) -> TransitionDataset:
    """``ds`` with the task the flags name (checked against Gymnasium's registry and the data's sizes); the
    fields the flags leave unset keep what the data say."""
    env_id = ds.env_id
    if flags.env_id is not None:
        try:
            gym.spec(flags.env_id)
        except gym.error.Error as err:
            raise DatasetError(f"--env-id {flags.env_id}: not a registered Gymnasium environment ({err})") from err
        env_id = flags.env_id
    refs = (ds.ref_min_score, ds.ref_max_score)
    if flags.ref_min_score is not None:
        refs = (flags.ref_min_score, flags.ref_max_score)
    if (env_id, *refs) == (ds.env_id, ds.ref_min_score, ds.ref_max_score):
        return ds
    # the constructor checks the observation and action sizes against the environment, naming the file
    return dataclasses.replace(ds, env_id=env_id, ref_min_score=refs[0], ref_max_score=refs[1])


def evaluable(ds: TransitionDataset) -> TransitionDataset:
    """``ds`` ready to score a policy on: without reference returns it gets :data:`RETURN_REF`, so that scores
    (and the data's level) are undiscounted returns. A dataset that names no environment is refused, saying
    which flag to add."""
    if ds.env_id is None:
        raise DatasetError(f"{ds.source}: field env_id: the dataset names no environment to evaluate in; {TASK_HINT}")
    if ds.ref_min_score is None or ds.ref_max_score is None:
        return dataclasses.replace(ds, ref_min_score=RETURN_REF[0], ref_max_score=RETURN_REF[1])
    return ds
