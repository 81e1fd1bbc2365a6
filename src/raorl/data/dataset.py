"""The in-memory form of every offline dataset: transitions, their statistics and the training batch.

Every reader (D4RL hdf5, Minari) produces one :class:`TransitionDataset`. Its constructor is the
last line of defence against bad data: shapes, value ranges, finiteness and the environment's
observation/action sizes are checked there, so nothing downstream ever trains on a malformed array.

The statistics (:class:`DatasetStats`) are computed once per source file and kept both on the
object and in a small JSON cache under ``$RAORL_CACHE_DIR/stats`` (default ``~/.cache/raorl``),
keyed by the file's resolved path, size and modification time (for a Minari dataset also those of
its ``metadata.json``, whose ``dataset_id`` decides the reader's conventions).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import h5py
import numpy as np

from raorl import evaluation
from raorl.checkpoint import atomic_write_bytes
from raorl.data.spec import DatasetSpec
from raorl.data.spec import parse as parse_spec

STATS_FORMAT = 2
"""Version of the stats cache and of the readers' conventions; bumping it invalidates old entries.
2: ``state_diff`` leaves out rows without a real successor, ``return_min`` / ``return_max`` leave out a
last episode the data cut short, D4RL's AntMaze episodes end at timeouts only."""

OBS_STD_FLOOR = 1e-3
"""Lower bound on the per-dimension observation std, so constant dimensions normalise to 0, not inf."""


class DatasetError(ValueError):
    """Bad dataset input. The message names the file (or id) and the field at fault."""


def fail(source: str | Path, field_name: str, problem: str) -> DatasetError:
    """The one message format for bad input: ``<file>: field '<field>': <problem>``."""
    return DatasetError(f"{source}: field {field_name!r}: {problem}")


class Batch(NamedTuple):
    """What an algorithm's ``update`` receives (docs/design.md); all float32, states in network units."""

    observations: Any
    actions: Any
    rewards: Any
    next_observations: Any
    next_actions: Any
    dones: Any


@dataclass(frozen=True, eq=False)
class DatasetStats:
    """Summary statistics of a :class:`TransitionDataset`, computed once per source file."""

    obs_mean: np.ndarray
    """(obs_dim,) mean of the observations (the state normalisation of TD3+BC / ReBRAC)."""
    obs_std: np.ndarray
    """(obs_dim,) std of the observations, floored at 1e-3."""
    state_diff: np.ndarray
    """(obs_dim,) mean |s' - s| over the transitions whose s' is the state that really followed
    (:attr:`TransitionDataset.has_successor`): the "state differences" scaling RAORL's eps (paper Sec. 4.4)."""
    return_mean: float
    """Mean undiscounted return over the dataset's episodes."""
    return_std: float
    """Population std of the episode returns."""
    return_min: float
    """Smallest return of the finished episodes (IQL's reward normalisation uses max - min). As in CORL's
    ``return_reward_range``, a last episode the data stop in the middle of
    (:attr:`TransitionDataset.last_episode_cut`) is left out, unless it is the only one."""
    return_max: float
    """Largest return of the finished episodes (same rule as ``return_min``)."""
    n_transitions: int
    """Number of transitions."""
    n_episodes: int
    """Number of episodes (a trailing partial episode counts as one)."""

    def to_json(self) -> dict[str, Any]:
        return {f.name: (v.tolist() if isinstance(v := getattr(self, f.name), np.ndarray) else v) for f in fields(self)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> DatasetStats:
        vectors = {"obs_mean", "obs_std", "state_diff"}
        return cls(**{
            f.name: np.asarray(data[f.name], dtype=np.float32) if f.name in vectors else data[f.name]
            for f in fields(cls)
        })


def compute_stats(ds: TransitionDataset) -> DatasetStats:
    """Observation moments, mean absolute state difference and per-episode return statistics.

    The state difference is mean_i |s'_i - s_i| per dimension, "the absolute disparity between
    consecutive states" that the paper multiplies by eps (Sec. 4.4), over the rows whose s' really
    followed s: a next episode's reset state would count a teleport as a step. Sums run in float64 so
    that a million float32 rows do not lose precision.
    """
    obs64 = ds.observations.astype(np.float64)
    returns = np.add.reduceat(ds.rewards.astype(np.float64), ds.episode_starts)
    rows = slice(None) if ds.has_successor is None else ds.has_successor
    if ds.has_successor is not None and not ds.has_successor.any():
        raise fail(ds.source, "next_observations", "no transition has a real successor state, "
                                                   "so the state difference is undefined")
    state_diff = np.abs(ds.next_observations[rows].astype(np.float64) - obs64[rows]).mean(axis=0)
    finished = returns[:-1] if ds.last_episode_cut and returns.size > 1 else returns
    return DatasetStats(
        obs_mean=obs64.mean(axis=0).astype(np.float32),
        obs_std=np.maximum(obs64.std(axis=0), OBS_STD_FLOOR).astype(np.float32),
        state_diff=state_diff.astype(np.float32),
        return_mean=float(returns.mean()),
        return_std=float(returns.std()),
        return_min=float(finished.min()),
        return_max=float(finished.max()),
        n_transitions=int(ds.rewards.shape[0]),
        n_episodes=int(ds.episode_starts.shape[0]),
    )


def stats_cache_dir() -> Path:
    """Where cached statistics live: ``$RAORL_CACHE_DIR/stats``, default ``~/.cache/raorl/stats``."""
    return Path(os.environ.get("RAORL_CACHE_DIR", Path.home() / ".cache" / "raorl")).expanduser() / "stats"


def source_key(path: str | Path, *companions: str | Path) -> str:
    """Cache key of a source file: its resolved path, size and mtime (plus the reader conventions' version),
    and the size and mtime of each ``companions`` file that changes how it is read (a Minari
    ``metadata.json``)."""
    path = Path(path).resolve()
    st = path.stat()
    text = f"{STATS_FORMAT}|{path}|{st.st_size}|{st.st_mtime_ns}"
    for other in companions:
        other_st = Path(other).stat()
        text += f"|{other_st.st_size}|{other_st.st_mtime_ns}"
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _read_cached_stats(key: str, n_transitions: int) -> DatasetStats | None:
    try:
        data = json.loads((stats_cache_dir() / f"{key}.json").read_text())
        stats = DatasetStats.from_json(data["stats"])
    except (OSError, ValueError, KeyError, TypeError):
        # A missing or damaged cache entry is not the user's data being bad: just recompute.
        return None
    return stats if data.get("key") == key and stats.n_transitions == n_transitions else None


def _write_cached_stats(key: str, stats: DatasetStats, source: str) -> None:
    payload = {"key": key, "source": source, "stats": stats.to_json()}
    try:
        atomic_write_bytes(stats_cache_dir() / f"{key}.json", json.dumps(payload).encode())
    except OSError as e:
        warnings.warn(f"could not cache dataset statistics in {stats_cache_dir()}: {e}", stacklevel=3)


@functools.lru_cache(maxsize=None)
def env_shapes(env_id: str) -> tuple[tuple[int, ...], tuple[int, ...]] | None:
    """(observation shape, action shape) of a Gymnasium task, or None if Gymnasium does not know it.

    Cached per id because building a MuJoCo env costs a fraction of a second.
    """
    try:
        env = evaluation.make_env(env_id)
    except gym.error.Error as e:
        warnings.warn(f"cannot check the dataset against {env_id!r}: {e}", stacklevel=2)
        return None
    shapes = (env.observation_space.shape, env.action_space.shape)
    env.close()
    return shapes


@functools.lru_cache(maxsize=None)
def time_limit(env_id: str | None) -> int | None:
    """The ``max_episode_steps`` Gymnasium registers for ``env_id``, or None where it knows none."""
    if env_id is None:
        return None
    try:
        return gym.spec(env_id).max_episode_steps
    except gym.error.Error:
        return None


def episode_cut(terminated: bool, truncated: bool, length: int, limit: int | None) -> bool:
    """Whether an episode stopped before its end: no end flag at all, or a truncation before the time
    limit ``limit`` (a collection budget ran out, which files flag like a time limit). CORL's
    ``return_reward_range`` likewise counts only episodes that end in a terminal or reach the limit."""
    return not terminated and (not truncated or (limit is not None and length < limit))


def first_bad_row(array: np.ndarray) -> int | None:
    """Index of the first row holding NaN or inf, or None when every value is finite."""
    finite = np.isfinite(array)
    if finite.all():
        return None
    rows = finite.reshape(finite.shape[0], -1).all(axis=1) if finite.ndim > 1 else finite
    return int(np.argmin(rows))


@contextmanager
def open_hdf5(path: str | Path) -> Iterator[h5py.File]:
    """Open an HDF5 file for reading; a truncated or corrupt file becomes a :class:`DatasetError`."""
    try:
        file = h5py.File(path, "r")
    except OSError as e:
        raise DatasetError(f"{path}: cannot be opened as HDF5 (truncated or corrupt?): {e}") from e
    with file:
        yield file


def lookup(file: h5py.File, key: str, source: str | Path) -> h5py.Group | h5py.Dataset | None:
    """The object at ``key`` in an open HDF5 file, or None; a damaged link table is a :class:`DatasetError`."""
    try:
        return file.get(key)
    except (OSError, RuntimeError, ValueError) as e:
        raise fail(source, key, f"cannot be looked up, the file looks corrupt ({e})") from e


def read_array(file: h5py.File, key: str, source: str | Path) -> np.ndarray:
    """Read the numeric dataset ``key`` of an open HDF5 file, with a clear error for every way it can fail.

    Uses h5py's low-level API: it is about twice as fast as ``file[key][()]``, which matters for
    Minari files holding one small group per episode.
    """
    try:
        dset = h5py.h5d.open(file.id, key.encode())
    except KeyError:
        if isinstance(lookup(file, key, source), h5py.Group):
            raise fail(source, key, "is a group (a Dict or Tuple space); only flat Box spaces are supported") from None
        raise fail(source, key, "missing") from None
    except (OSError, RuntimeError, ValueError) as e:
        raise fail(source, key, f"cannot be read, the file looks corrupt ({e})") from e
    if dset.dtype.kind not in "biuf":
        raise fail(source, key, f"dtype {dset.dtype} cannot be cast to float32")
    out = np.empty(dset.shape, dtype=dset.dtype)
    try:
        if out.size:
            dset.read(h5py.h5s.ALL, h5py.h5s.ALL, out)
    except (OSError, RuntimeError, ValueError, TypeError) as e:
        raise fail(source, key, f"cannot be read, the file looks corrupt ({e})") from e
    return out


def next_actions_within(actions: np.ndarray, episode_ends: np.ndarray) -> np.ndarray:
    """``actions[i + 1]`` inside an episode and ``actions[i]`` at each episode's last transition (docs/design.md)."""
    out = np.empty_like(actions)
    out[:-1] = actions[1:]
    out[episode_ends - 1] = actions[episode_ends - 1]
    return out


_FLOAT_FIELDS = ("observations", "actions", "rewards", "next_observations", "next_actions", "terminals", "timeouts")


@dataclass(frozen=True, eq=False)
class TransitionDataset:
    """Transitions (s, a, r, s', a') with episode boundaries; arrays float32 and read-only.

    The constructor validates everything and takes ownership of the arrays (it marks them read-only).
    """

    observations: np.ndarray
    """(N, obs_dim) states s."""
    actions: np.ndarray
    """(N, act_dim) actions a taken in s."""
    rewards: np.ndarray
    """(N,) rewards r(s, a)."""
    next_observations: np.ndarray
    """(N, obs_dim) successor states s'."""
    next_actions: np.ndarray
    """(N, act_dim) action taken at s'; the transition's own action where the data hold none (a terminal,
    or the last step of an episode whose next state is not followed by a recorded action)."""
    terminals: np.ndarray
    """(N,) 1.0 where s' is a true terminal state (masks the bootstrap)."""
    timeouts: np.ndarray
    """(N,) 1.0 at the last transition of an episode cut by a time limit (or by the end of the data)."""
    episode_starts: np.ndarray
    """(E,) int64 index of each episode's first transition."""
    episode_ends: np.ndarray
    """(E,) int64 index one past each episode's last transition."""
    env_id: str | None
    """Gymnasium id the data belongs to (observation/action sizes are checked against it)."""
    ref_min_score: float | None
    """Return of a random policy, for D4RL-normalised scores."""
    ref_max_score: float | None
    """Return of an expert policy, for D4RL-normalised scores."""
    name: str
    """The id or path the dataset was loaded from."""
    source: str
    """The file actually read."""
    stats_key: str | None = field(default=None, repr=False)
    """Key of the on-disk stats cache (see :func:`source_key`); None keeps statistics in memory only."""
    has_successor: np.ndarray | None = field(default=None, repr=False)
    """(N,) bool, False where ``next_observations`` is not the state that followed (a D4RL file without
    ``next_observations`` gives a terminal row the next episode's reset state); None: every row's is.
    ``state_diff`` is measured where it is True; Bellman targets need no mask, ``terminals`` covers them."""
    last_episode_cut: bool = False
    """The data stop in the middle of the last episode (:func:`episode_cut`): its return is left out of
    ``return_min`` / ``return_max``."""
    dataset_id: str | None = None
    """The id the data give themselves (a Minari ``metadata.json``'s ``dataset_id``), which names the
    data better than a folder path; None where the source records none."""

    @cached_property
    def spec(self) -> DatasetSpec:
        """What the data's own id (else ``name``) says: source, family and level, parsed once. A dataset
        folder copied elsewhere thus keeps its family and the per-family conventions that go with it."""
        return parse_spec(self.dataset_id or self.name)

    def __post_init__(self) -> None:
        where = self.source
        for name in _FLOAT_FIELDS:
            value = np.asarray(getattr(self, name))
            if value.dtype.kind not in "biuf":
                raise fail(where, name, f"dtype {value.dtype} cannot be cast to float32")
            with np.errstate(over="ignore"):  # overflow becomes inf, reported just below with its position
                value = value.astype(np.float32, copy=False)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        obs, act = self.observations, self.actions
        if obs.ndim != 2 or obs.shape[0] == 0 or obs.shape[1] == 0:
            raise fail(where, "observations", f"expected a non-empty (N, obs_dim) array, got shape {obs.shape}")
        if act.ndim != 2 or act.shape[1] == 0:
            raise fail(where, "actions", f"expected an (N, act_dim) array, got shape {act.shape}")
        n = obs.shape[0]
        expected = {"actions": (n, act.shape[1]), "next_observations": obs.shape, "next_actions": (n, act.shape[1]),
                    "rewards": (n,), "terminals": (n,), "timeouts": (n,)}
        for name, shape in expected.items():
            if getattr(self, name).shape != shape:
                raise fail(where, name, f"shape {getattr(self, name).shape} does not match {shape} "
                                        f"implied by observations {obs.shape}")
        for name in _FLOAT_FIELDS:
            row = first_bad_row(getattr(self, name))
            if row is not None:
                raise fail(where, name, f"NaN or inf at transition {row} (or a value beyond float32's range)")
        for name in ("terminals", "timeouts"):
            flags = getattr(self, name)
            if not np.all((flags == 0.0) | (flags == 1.0)):
                raise fail(where, name, f"flags must be 0 or 1, found {flags[(flags != 0) & (flags != 1)][0]}")
        self._check_episodes(n)
        if self.has_successor is not None:
            mask = np.asarray(self.has_successor)
            if mask.dtype != bool or mask.shape != (n,):
                raise fail(where, "has_successor", f"expected ({n},) booleans, got {mask.dtype} {mask.shape}")
            mask.flags.writeable = False
            object.__setattr__(self, "has_successor", mask)
        if self.env_id is not None and (shapes := env_shapes(self.env_id)) is not None:
            for name, got, want in (("observations", obs.shape[1:], shapes[0]), ("actions", act.shape[1:], shapes[1])):
                if got != want:
                    raise fail(where, name, f"size {got} does not match the environment {self.env_id} ({want})")

    def _check_episodes(self, n: int) -> None:
        starts = np.asarray(self.episode_starts, dtype=np.int64)
        ends = np.asarray(self.episode_ends, dtype=np.int64)
        for name, value in (("episode_starts", starts), ("episode_ends", ends)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        ok = (
            starts.ndim == 1 and starts.shape == ends.shape and starts.size > 0
            and starts[0] == 0 and ends[-1] == n and np.all(ends > starts) and np.array_equal(starts[1:], ends[:-1])
        )
        if not ok:
            raise fail(self.source, "episode_ends", f"episodes must tile the {n} transitions in order")

    @functools.cached_property
    def stats(self) -> DatasetStats:
        """Statistics, computed once: from the disk cache when the source file is unchanged."""
        n = int(self.rewards.shape[0])
        if self.stats_key is not None and (cached := _read_cached_stats(self.stats_key, n)) is not None:
            return cached
        stats = compute_stats(self)
        if self.stats_key is not None:
            _write_cached_stats(self.stats_key, stats, self.source)
        return stats

    @cached_property
    def data_level(self) -> float | None:
        """The data's own score in the units evaluation reports: for AntMaze the share of episodes that
        reach the goal x 100 (D4RL's AntMaze normalisation is success x 100), otherwise the D4RL-normalised
        mean episode return (the "behaviour" level a learned policy is expected to reach at least).
        None without reference scores."""
        from raorl.data.antmaze.summary import frame_of, success_rate

        if frame_of(self.spec) is not None:
            return 100.0 * success_rate(self.rewards, self.episode_starts)
        if self.ref_min_score is None or self.ref_max_score is None:
            return None
        return float(self.normalized_score(self.stats.return_mean))

    def normalized_score(self, returns: np.ndarray | float) -> np.ndarray:
        """D4RL's 100 * (R - ref_min) / (ref_max - ref_min) (Fu et al., 2020) with this dataset's references."""
        if self.ref_min_score is None or self.ref_max_score is None:
            raise fail(self.name, "ref_min_score", "no reference scores are known for this dataset")
        return evaluation.normalized_score(returns, self.ref_min_score, self.ref_max_score)


def describe(ds: TransitionDataset) -> str:
    """Multi-line summary for ``raorl data info``: sizes, episode returns, for AntMaze the success rate
    and maze coverage, and the state-difference scale."""
    s = ds.stats
    n_term, n_trunc = int(ds.terminals.sum()), int(ds.timeouts.sum())
    lines = [
        f"dataset       {ds.name}",
        f"source        {ds.source}",
        f"environment   {ds.env_id or 'unknown'}",
        f"transitions   {s.n_transitions:,} in {s.n_episodes:,} episodes "
        f"({n_term:,} terminal, {n_trunc:,} time-limited)",
        f"obs / action  {ds.observations.shape[1]} / {ds.actions.shape[1]}",
        f"return        min {s.return_min:.1f}  mean {s.return_mean:.1f}  max {s.return_max:.1f}  "
        f"(std {s.return_std:.1f})",
    ]
    from raorl.data.antmaze.summary import coverage, frame_of, success_rate, upright_at_end

    if (frame := frame_of(ds.spec)) is not None:
        # the data's episodes go on at the goal, so a return counts steps there, not D4RL's 0/1 evaluation return
        lines.append("normalised    n/a (AntMaze data: a return counts the steps spent at the goal; "
                     "the data's score is its success rate)")
        lines.append(f"success       {100 * success_rate(ds.rewards, ds.episode_starts):.1f}% of episodes reach "
                     f"the evaluation goal; the data visit {100 * coverage(ds.observations[:, :2], frame):.0f}% "
                     f"of the {frame.maze.name} maze's free cells")
        lines.append(f"upright       {100 * upright_at_end(ds.next_observations, ds.episode_starts):.1f}% of episodes "
                     "end with the ant on its feet (the others turned it over)")
    elif ds.ref_min_score is not None and ds.ref_max_score is not None:
        lo, mean, hi = ds.normalized_score(np.array([s.return_min, s.return_mean, s.return_max]))
        lines.append(f"normalised    min {lo:.1f}  mean {mean:.1f}  max {hi:.1f}  "
                     f"(reference {ds.ref_min_score:g} .. {ds.ref_max_score:g})")
    else:
        lines.append("normalised    n/a (no reference scores)")
    d = s.state_diff
    vector = np.array2string(d, precision=4, separator=", ", max_line_width=88)
    lines.append(f"state diff    mean {d.mean():.4g}  min {d.min():.4g}  max {d.max():.4g}  (mean |s' - s| per dim)")
    lines += ["              " + line for line in vector.splitlines()]
    return "\n".join(lines)
