"""Names the project knows: D4RL reference returns, task families and the locally built dataset ids."""

from __future__ import annotations

from raorl.env_ids import GOAL_ANT_ENV_ID, adroit_env_id, antmaze_env_id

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

ANTMAZE_LEVELS: tuple[str, ...] = (
    "umaze", "umaze-diverse", "medium-play", "medium-diverse", "large-play", "large-diverse",
)
"""D4RL's six AntMaze datasets, <maze>[-<play|diverse>]; also the levels of raorl/antmaze/<level>-v0."""

ADROIT_TASKS: tuple[str, ...] = ("pen", "door", "hammer", "relocate")
ADROIT_LEVELS: tuple[str, ...] = ("human", "cloned", "expert")
PEN_LEVELS: tuple[str, ...] = ("expert", "cloned")
"""The levels of raorl/pen/<level>-v0 built here (raorl.data.adroit.build); human needs human demonstrations."""


def antmaze_maze(level: str) -> str:
    """The maze of an AntMaze level: umaze-diverse -> umaze."""
    return level.split("-")[0]


def evaluation_env_id(family: str | None, level: str | None, minari: bool = False) -> str | None:
    """The task a dataset of ``family`` and ``level`` is evaluated in, or None if the names do not say.

    MuJoCo families: the Gymnasium v5 task (D4RL's v2 data has its sizes). AntMaze: D4RL's evaluation
    of the level's maze, in Gymnasium-Robotics' frame for Minari's data (``minari``), else in D4RL's.
    Adroit: D4RL's v1 hand task, whatever the level (human, cloned and expert share it)."""
    if family in LOCAL_TASKS:
        return LOCAL_TASKS[family]
    if family == "antmaze" and level in ANTMAZE_LEVELS:
        return antmaze_env_id(antmaze_maze(level), d4rl_frame=not minari)
    if family in ADROIT_TASKS:
        return adroit_env_id(family)
    return None


_D4RL_HOST = "http://rail.eecs.berkeley.edu/datasets/offline_rl"

_D4RL_ANTMAZE_FILES: dict[str, str] = {
    "umaze": "u-maze_noisy_multistart_False_multigoal_False",
    "umaze-diverse": "u-maze_noisy_multistart_True_multigoal_True",
    "medium-play": "big-maze_noisy_multistart_True_multigoal_False",
    "medium-diverse": "big-maze_noisy_multistart_True_multigoal_True",
    "large-play": "hardest-maze_noisy_multistart_True_multigoal_False",
    "large-diverse": "hardest-maze_noisy_multistart_True_multigoal_True",
}

D4RL_URLS: dict[str, str] = {
    **{f"antmaze-{level}-v0": f"{_D4RL_HOST}/ant_maze_new/Ant_maze_{name}_sparse.hdf5"
       for level, name in _D4RL_ANTMAZE_FILES.items()},
    **{f"antmaze-{level}-v2": f"{_D4RL_HOST}/ant_maze_v2/Ant_maze_{name}_sparse_fixed.hdf5"
       for level, name in _D4RL_ANTMAZE_FILES.items()},
    **{f"{task}-{level}-v1": f"{_D4RL_HOST}/hand_dapg_v1/{task}-{level}-v1.hdf5"
       for task in ADROIT_TASKS for level in ADROIT_LEVELS},
}
"""Download addresses of D4RL's AntMaze (v0, v2) and Adroit (v1) files (``d4rl/infos.py``)."""

D4RL_FILE_IDS: dict[str, str] = {url.rsplit("/", 1)[1]: dataset_id for dataset_id, url in D4RL_URLS.items()}
"""D4RL's own file name (the last part of its address) -> its dataset id."""

MINARI_IDS: tuple[str, ...] = (
    *(f"D4RL/antmaze/{level}-v1" for level in ANTMAZE_LEVELS),
    *(f"D4RL/{task}/{level}-v2" for task in ADROIT_TASKS for level in ADROIT_LEVELS),
)
"""Minari's remote copies of D4RL's AntMaze and Adroit datasets (fetched with ``download=True``)."""


BEHAVIOUR_TASKS: dict[str, tuple[str, str]] = {
    **{family: (env_id, family) for family, env_id in LOCAL_TASKS.items()},
    "antmaze": (GOAL_ANT_ENV_ID, "ant"),
    "pen": (adroit_env_id("pen"), "pen"),
}
"""family -> (task its behaviour policy trains on, family whose reference returns score it). The
goal-reaching ant is scored on D4RL's Ant scale, a rough yardstick: the AntMaze datasets' own
measure is their success rate. Pen trains on D4RL's pen task itself (raorl.envs.adroit), scored on D4RL's
pen scale (100 = its DAPG expert's mean return)."""


SMALL_SUFFIX = "-small"
"""Marks the reduced variant of a locally built dataset (every step budget / 10): raorl/hopper/medium-small-v0."""

MUJOCO_ID_PATTERN = f"raorl/<{'|'.join(LOCAL_TASKS)}>/<{'|'.join(LEVELS)}>[{SMALL_SUFFIX}]-v0"
ANTMAZE_ID_PATTERN = f"raorl/antmaze/<{'|'.join(ANTMAZE_LEVELS)}>[{SMALL_SUFFIX}]-v0"
ADROIT_ID_PATTERN = f"raorl/pen/<{'|'.join(PEN_LEVELS)}>[{SMALL_SUFFIX}]-v0"
"""The locally buildable ids (:func:`local_dataset_ids`, :func:`antmaze_dataset_ids`) as patterns, for messages."""


def local_dataset_ids() -> list[str]:
    """Every locally buildable MuJoCo dataset id, ``raorl/<family>/<level>[-small]-v0``."""
    return [
        f"raorl/{family}/{level}{suffix}-v0"
        for family in LOCAL_TASKS
        for suffix in ("", SMALL_SUFFIX)
        for level in LEVELS
    ]


def antmaze_dataset_ids() -> list[str]:
    """Every locally buildable AntMaze dataset id, ``raorl/antmaze/<level>[-small]-v0``."""
    return [f"raorl/antmaze/{level}{suffix}-v0" for suffix in ("", SMALL_SUFFIX) for level in ANTMAZE_LEVELS]


def pen_dataset_ids() -> list[str]:
    """Every locally buildable pen dataset id, ``raorl/pen/<level>[-small]-v0``."""
    return [f"raorl/pen/{level}{suffix}-v0" for suffix in ("", SMALL_SUFFIX) for level in PEN_LEVELS]
