"""Names the project knows: D4RL reference returns, task families and the locally built dataset ids."""

from __future__ import annotations

from dataclasses import dataclass

# D4RL's reference returns (random policy, expert policy) per environment family, from
# d4rl/infos.py; used by the normalised score 100 * (R - min) / (max - min).
REF_SCORES: dict[str, tuple[float, float]] = {
    "hopper": (-20.272305, 3234.3),
    "halfcheetah": (-280.178953, 12135.0),
    "walker2d": (1.629008, 4592.3),
    "ant": (-325.6, 3879.7),
    "antmaze": (0.0, 1.0),
    "pen": (96.262799, 3076.8331017826877),
    "hammer": (-274.856578, 12794.134825156867),
    "door": (-56.512833, 2880.5693087298737),
    "relocate": (-6.425911, 4233.877797728884),
}

# The Gymnasium v5 MuJoCo task behind each locally built family.
LOCAL_TASKS: dict[str, str] = {
    "hopper": "Hopper-v5",
    "halfcheetah": "HalfCheetah-v5",
    "walker2d": "Walker2d-v5",
}

LEVELS: tuple[str, ...] = ("random", "medium", "expert", "medium-replay", "medium-expert")


@dataclass(frozen=True)
class TaskInfo:
    family: str
    env_id: str
    ref_min: float
    ref_max: float


def task_info(name: str) -> TaskInfo:
    """Resolve a family ('hopper'), a Gymnasium id ('Hopper-v5') or a dataset id to its task."""
    low = name.lower()
    for family, env_id in LOCAL_TASKS.items():
        if low == family or low == env_id.lower():
            return TaskInfo(family, env_id, *REF_SCORES[family])
    from raorl.data.spec import family_of

    family = family_of(name)
    if family is None or family not in LOCAL_TASKS:
        known = ", ".join(sorted(LOCAL_TASKS) + sorted(LOCAL_TASKS.values()))
        raise KeyError(f"unknown task {name!r}; known: {known}")
    return TaskInfo(family, LOCAL_TASKS[family], *REF_SCORES[family])


SMALL_SUFFIX = "-small"
"""Marks the reduced variant of a locally built dataset (every step budget / 10): raorl/hopper/medium-small-v0."""


def local_dataset_ids() -> list[str]:
    """Every locally buildable dataset id, ``raorl/<family>/<level>[-small]-v0``."""
    return [
        f"raorl/{family}/{level}{suffix}-v0"
        for family in LOCAL_TASKS
        for suffix in ("", SMALL_SUFFIX)
        for level in LEVELS
    ]
