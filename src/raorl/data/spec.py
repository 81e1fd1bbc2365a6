"""What a dataset id or path names, parsed once: :class:`DatasetSpec`.

Every other module takes the parsed spec (or ``TransitionDataset.spec``) instead of re-reading
the string: configs choose per-dataset hyperparameters from ``family`` and ``level``, the profile
choice reads ``source``, sweeps and run directories are named by ``slug``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from raorl.data.registry import (
    ADROIT_TASKS,
    ANTMAZE_LEVELS,
    D4RL_FILE_IDS,
    LEVELS,
    LOCAL_TASKS,
    PEN_LEVELS,
    REF_SCORES,
    SMALL_SUFFIX,
    evaluation_env_id,
)

Source = Literal["raorl", "minari", "d4rl"]

KNOWN_LEVELS: tuple[str, ...] = LEVELS + ("full-replay",) + ANTMAZE_LEVELS + ("human", "cloned")
"""Dataset levels of D4RL / Minari (MuJoCo, AntMaze, Adroit) and of the locally built datasets."""


@dataclass(frozen=True)
class DatasetSpec:
    """A dataset id or path, parsed: where it comes from and which task family and level it is."""

    name: str
    """The id or path as given."""
    source: Source
    """raorl: built locally by ``raorl data build``; minari: a Minari id or folder; d4rl: a D4RL name or hdf5 file."""
    family: str | None
    """D4RL environment family (hopper, antmaze, pen, ...), None if the name does not say."""
    level: str | None
    """Dataset level (medium, medium-replay, umaze-diverse, cloned, ...), None if the name does not say."""
    small: bool = False
    """The reduced (-small) variant of a locally built dataset."""

    @property
    def env_id(self) -> str | None:
        """The task the dataset is evaluated in where the name decides it (registry.evaluation_env_id):
        every source for MuJoCo, AntMaze and Adroit names, except Minari's MuJoCo datasets, whose
        files name their task. AntMaze ids of every version (v0, v1, v2) get D4RL's v2 evaluation."""
        if self.source == "minari" and self.family not in ("antmaze", *ADROIT_TASKS):
            return None
        return evaluation_env_id(self.family, self.level, minari=self.source == "minari")

    @property
    def slug(self) -> str:
        """File-name part: raorl/hopper/medium-v0 -> hopper-medium-v0, a/b/x.hdf5 -> x, D4RL/pen/human-v2 -> D4RL-pen-human-v2."""
        if self.name.endswith((".hdf5", ".h5")) or Path(self.name).is_file():
            text = Path(self.name).stem
        else:
            text = self.name.removeprefix("raorl/").replace("/", "-")
        return re.sub(r"[^A-Za-z0-9._-]", "_", text)


def family_of(name: str) -> str | None:
    """The D4RL environment family named in a dataset or env id ('hopper-medium-v2' -> 'hopper')."""
    tokens = set(re.split(r"[/\-_.]", name.lower()))
    return next((family for family in REF_SCORES if family in tokens), None)


def level_of(name: str) -> str | None:
    """The dataset level named in an id or path, searched from the last path component back,
    longest level first (medium-expert before medium), so directories do not shadow the file name."""
    for part in reversed(re.split(r"[/\\]", name.lower().replace("_", "-"))):
        for level in sorted(KNOWN_LEVELS, key=len, reverse=True):
            if re.search(rf"(?<![a-z0-9]){re.escape(level)}(?![a-z0-9])", part):
                return level
    return None


def parse_local_id(name: str) -> tuple[str, str, bool] | None:
    """(family, level, small) of a locally buildable id such as raorl/hopper/medium-replay-small-v0,
    raorl/antmaze/large-play-v0 or raorl/pen/cloned-v0, else None."""
    match = re.fullmatch(rf"raorl/([a-z0-9]+)/([a-z\-]+?)({re.escape(SMALL_SUFFIX)})?-v0", name)
    if match is None:
        return None
    mujoco = match[1] in LOCAL_TASKS and match[2] in LEVELS
    antmaze = match[1] == "antmaze" and match[2] in ANTMAZE_LEVELS
    if not (mujoco or antmaze or (match[1] == "pen" and match[2] in PEN_LEVELS)):
        return None
    return match[1], match[2], match[3] is not None


def parse(name: str | Path) -> DatasetSpec:
    """The spec of a dataset id or path (no file is opened)."""
    text = str(name)
    local = parse_local_id(text)
    if local is not None:
        return DatasetSpec(text, "raorl", *local)
    path = Path(text).expanduser()
    if path.suffix.lower() in (".hdf5", ".h5") or (not path.is_dir() and "/" not in text):
        source: Source = "d4rl"
    else:
        source = "minari"
    # D4RL's own AntMaze file names (Ant_maze_big-maze_noisy_...) name neither family nor level
    known = D4RL_FILE_IDS.get(path.name)
    if known is not None:
        return DatasetSpec(text, "d4rl", family_of(known), level_of(known))
    return DatasetSpec(text, source, family_of(path.name if source == "d4rl" else text), level_of(text))
