"""Writing episodes as a Minari dataset (staged, then moved in place) and reading a built segment back."""

from __future__ import annotations

import contextlib
import importlib.metadata
import json
import os
import shutil
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import minari
import numpy as np
from minari.data_collector import EpisodeBuffer
from minari.namespace import create_namespace, list_local_namespaces

from raorl.data.build.manifest import Segment
from raorl.data.build.rollout import Episode
from raorl.data.minari_io import read_episodes
from raorl.data.registry import SMALL_SUFFIX
from raorl.evaluation import make_env, normalized_score
from raorl.machine import cpu_record

ALGORITHM_NAME = "SAC (raorl.data.behaviour)"


def segment_source(family: str, small: bool, seg: Segment) -> str:
    return f"raorl/{family}/{seg.label}{SMALL_SUFFIX if small else ''}-v0"


def built_segment(root: Path, family: str, small: bool, seg: Segment, seed: int) -> list[Episode] | None:
    """The episodes of ``seg`` from the one-segment dataset of the same label (medium-expert = medium +
    expert), if it is built with the same actor, budget and seed; rollouts are deterministic in
    those, so reading them back gives the very episodes a new rollout would (a test checks it)."""
    data = root / segment_source(family, small, seg) / "data"
    try:
        metadata = json.loads((data / "metadata.json").read_text())
        built = metadata["raorl"]
        (only,) = built["segments"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    wanted = {"label": seg.label, "sha256": seg.checkpoint.sha256, "steps": seg.steps}
    if built.get("seed") != seed or any(only.get(k) != v for k, v in wanted.items()):
        return None
    _, stored = read_episodes(data / "main_data.hdf5", metadata, data / "metadata.json")
    return [Episode(k, ep["seed"], ep["observations"], ep["actions"], ep["rewards"], bool(ep["terminations"][-1]),
                    bool(ep["truncations"][-1])) for k, ep in enumerate(stored)]


@contextlib.contextmanager
def minari_root_at(root: Path) -> Iterator[None]:
    """Point Minari at ``root`` for the duration: it reads its root only from MINARI_DATASETS_PATH."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if old is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def episode_summary(episodes: Sequence[Episode], ref_min: float, ref_max: float) -> dict[str, float | int]:
    """Transitions, episodes, terminal/truncation counts and per-episode return statistics."""
    returns = np.array([ep.rewards.astype(np.float64).sum() for ep in episodes])
    return {
        "n_transitions": int(sum(len(ep) for ep in episodes)),
        "n_episodes": len(episodes),
        "n_terminated": int(sum(ep.terminated for ep in episodes)),
        "n_truncated": int(sum(ep.truncated for ep in episodes)),
        "return_mean": float(returns.mean()),
        "return_std": float(returns.std()),
        "return_min": float(returns.min()),
        "return_max": float(returns.max()),
        "normalized_mean": float(normalized_score(returns.mean(), ref_min, ref_max)),
    }


def refuse_existing(target: Path, overwrite: bool) -> None:
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target} exists; rebuild it with overwrite=True (`raorl data build --overwrite`)")


def _episode_buffer(position: int, ep: Episode) -> EpisodeBuffer:
    terminations = np.zeros(len(ep), bool)
    truncations = np.zeros(len(ep), bool)
    terminations[-1], truncations[-1] = ep.terminated, ep.truncated
    return EpisodeBuffer(id=position, seed=ep.seed, observations=ep.observations, actions=ep.actions,
                         rewards=ep.rewards, terminations=terminations, truncations=truncations)


def write_minari(dataset_id: str, episodes: Sequence[Episode], env_id: str, ref: tuple[float, float],
           description: str, extra: dict[str, Any], root: Path, overwrite: bool, algorithm: str = ALGORITHM_NAME,
           packages: Sequence[str] = ("gymnasium", "mujoco")) -> None:
    """Write with Minari's own writer into a hidden staging folder of ``root``, then move it in place,
    so that an interrupted build never leaves a half-written dataset behind. ``algorithm`` is what
    collected the data and ``packages`` those its environment needs (Minari's ``algorithm_name`` and
    ``requirements``, with their installed versions)."""
    env = make_env(env_id)
    space = env.observation_space
    # float32 as in D4RL's files: halves the size, and loaders train in float32 anyway
    obs_space = gym.spaces.Box(space.low.astype(np.float32), space.high.astype(np.float32), dtype=np.float32)
    target = root / dataset_id
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".raorl-build-", dir=root) as staging:
        with minari_root_at(Path(staging)), warnings.catch_warnings():
            # author_email has no meaningful value for a locally built dataset
            warnings.filterwarnings("ignore", message=".*author_email.*")
            dataset = minari.create_dataset_from_buffers(
                dataset_id=dataset_id,
                buffer=[_episode_buffer(k, ep) for k, ep in enumerate(episodes)],
                env=env,
                eval_env=env_id,
                algorithm_name=algorithm,
                author="raorl",
                code_permalink=f"raorl {importlib.metadata.version('raorl')} (raorl.data.build)",
                observation_space=obs_space,
                ref_min_score=ref[0],
                ref_max_score=ref[1],
                description=description,
                requirements=[f"{p}=={importlib.metadata.version(p)}" for p in packages],
            )
            dataset.storage.update_metadata({"raorl": {**extra, **cpu_record()}})
        env.close()
        refuse_existing(target, overwrite)  # again: another build may have finished meanwhile
        if target.exists():
            shutil.rmtree(target)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(Path(staging) / dataset_id), str(target))
    with minari_root_at(root):
        namespace = dataset_id.rsplit("/", 1)[0]
        if namespace not in list_local_namespaces():
            create_namespace(namespace, description="Datasets built locally by raorl.data.build")
