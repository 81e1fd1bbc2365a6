"""The AntMaze and Adroit rows of ``raorl data list``: the buildable mazes, and where D4RL's and
Minari's files come from when they are not on this machine.

Adroit's data are human demonstrations (and policies cloned from them): they cannot be rebuilt
here, so their rows say where to download them. AntMaze can be either downloaded or built.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

from raorl.data.behaviour import default_asset_dir
from raorl.data.build import DatasetEntry
from raorl.data.d4rl import d4rl_dir
from raorl.data.registry import ADROIT_TASKS, D4RL_URLS, MINARI_IDS, antmaze_dataset_ids, pen_dataset_ids
from raorl.data.spec import parse as parse_spec

REMOTE_D4RL = tuple(i for i in D4RL_URLS if i.endswith("-v2") or parse_spec(i).family in ADROIT_TASKS)
"""The D4RL files the list points to: AntMaze v2 (CORL's and the paper's) and Adroit v1."""


def _demonstrations(dataset_id: str) -> str:
    return "; human demonstrations, not buildable here" if parse_spec(dataset_id).family in ADROIT_TASKS else ""


def maze_and_hand_entries(root: Path, present: Mapping[str, Mapping[str, Any]],
                          listed: Collection[str]) -> list[DatasetEntry]:
    """Rows for raorl/antmaze/* and raorl/pen/* (built in ``root`` or how to build them) and for D4RL's and Minari's
    AntMaze and Adroit ids not already ``listed`` (how to get them)."""
    trained = (default_asset_dir("antmaze") / "manifest.json").exists()
    hint = "" if trained else " (first train its policy: raorl behaviour train antmaze)"
    rows = []
    for dataset_id in antmaze_dataset_ids():
        meta = present.get(dataset_id)
        location = str(root / dataset_id) if meta else f"build: raorl data build {dataset_id}{hint}"
        steps, episodes = (meta.get("total_steps"), meta.get("total_episodes")) if meta else (None, None)
        rows.append(DatasetEntry(dataset_id, "raorl", meta is not None, location, steps, episodes))
    pen_trained = (default_asset_dir("pen") / "manifest.json").exists()
    for dataset_id in pen_dataset_ids():
        meta = present.get(dataset_id)
        first = "" if pen_trained else " (first train its policy: raorl behaviour train pen)"
        location = str(root / dataset_id) if meta else f"build: raorl data build {dataset_id}{first}"
        steps, episodes = (meta.get("total_steps"), meta.get("total_episodes")) if meta else (None, None)
        rows.append(DatasetEntry(dataset_id, "raorl", meta is not None, location, steps, episodes))
    for dataset_id in REMOTE_D4RL:
        if dataset_id not in listed:
            rows.append(DatasetEntry(dataset_id, "d4rl", False, f"download {D4RL_URLS[dataset_id]} into {d4rl_dir()}"
                                     f"{_demonstrations(dataset_id)}", None, None))
    for dataset_id in MINARI_IDS:
        if dataset_id not in listed and dataset_id not in present:
            rows.append(DatasetEntry(dataset_id, "minari", False, f"download: raorl data info {dataset_id} --download"
                                     f"{_demonstrations(dataset_id)}", None, None))
    return rows
