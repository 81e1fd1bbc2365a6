"""DatasetStats values (by hand and against numpy), the stats cache, normalised scores and describe()."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import raorl.data.dataset as dataset_mod
from raorl.data import DatasetError, TransitionDataset, describe, load
from raorl.data.dataset import next_actions_within


def make_dataset(obs: np.ndarray, next_obs: np.ndarray, rewards: np.ndarray, ends: list[int],
                 has_successor: np.ndarray | None = None, last_episode_cut: bool = False,
                 **kw: float) -> TransitionDataset:
    n = len(rewards)
    actions = np.zeros((n, 1), dtype=np.float32)
    ends_arr = np.array(ends, dtype=np.int64)
    terminals = np.zeros(n)
    terminals[ends_arr - 1] = 1.0
    return TransitionDataset(
        observations=obs, actions=actions, rewards=rewards, next_observations=next_obs,
        next_actions=next_actions_within(actions, ends_arr), terminals=terminals, timeouts=np.zeros(n),
        episode_starts=np.concatenate([[0], ends_arr[:-1]]), episode_ends=ends_arr,
        env_id=None, ref_min_score=kw.get("ref_min"), ref_max_score=kw.get("ref_max"), name="hand", source="memory",
        has_successor=has_successor, last_episode_cut=last_episode_cut,
    )


def test_stats_by_hand() -> None:
    ds = make_dataset(
        obs=np.array([[0.0, 5.0], [1.0, 5.0], [3.0, 5.0]]),
        next_obs=np.array([[1.0, 5.0], [3.0, 5.0], [6.0, 5.0]]),
        rewards=np.array([1.0, 2.0, 4.0]),
        ends=[2, 3],
    )
    s = ds.stats
    np.testing.assert_allclose(s.obs_mean, [4 / 3, 5.0], rtol=1e-6)
    # dim 0: deviations -4/3, -1/3, 5/3 -> variance 14/9; dim 1 is constant -> floored at 1e-3.
    np.testing.assert_allclose(s.obs_std, [np.sqrt(14) / 3, 1e-3], rtol=1e-6)
    np.testing.assert_allclose(s.state_diff, [2.0, 0.0])  # |1-0|, |3-1|, |6-3|
    # Episode returns 1 + 2 = 3 and 4.
    assert (s.return_mean, s.return_std, s.return_min, s.return_max) == (3.5, 0.5, 3.0, 4.0)
    assert (s.n_transitions, s.n_episodes) == (3, 2)
    assert s.obs_mean.dtype == s.obs_std.dtype == s.state_diff.dtype == np.float32


@settings(max_examples=25, deadline=None)
@given(lengths=st.lists(st.integers(1, 6), min_size=1, max_size=6), seed=st.integers(0, 2**16))
def test_stats_match_numpy(lengths: list[int], seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = sum(lengths)
    obs, next_obs = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    rewards = rng.normal(size=n)
    ds = make_dataset(obs, next_obs, rewards, list(np.cumsum(lengths)))
    s = ds.stats
    obs32, next32, rew32 = (x.astype(np.float32).astype(np.float64) for x in (obs, next_obs, rewards))
    np.testing.assert_allclose(s.obs_mean, obs32.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(s.obs_std, np.maximum(obs32.std(0), 1e-3), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(s.state_diff, np.abs(next32 - obs32).mean(0), rtol=1e-5, atol=1e-6)
    bounds = np.cumsum([0, *lengths])
    returns = np.array([rew32[a:b].sum() for a, b in zip(bounds[:-1], bounds[1:])])
    assert s.return_mean == pytest.approx(returns.mean())
    assert s.return_std == pytest.approx(returns.std(), abs=1e-9)
    assert (s.return_min, s.return_max) == (pytest.approx(returns.min()), pytest.approx(returns.max()))
    assert (s.n_transitions, s.n_episodes) == (n, len(lengths))


def test_stats_of_a_loaded_file(write_d4rl, raw_d4rl) -> None:
    ds = load(write_d4rl())
    kept = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 10])
    obs = raw_d4rl["observations"][kept]
    np.testing.assert_allclose(ds.stats.obs_mean, obs.mean(0), rtol=1e-6)
    np.testing.assert_allclose(ds.stats.state_diff, np.ones(11))  # row-coded: s' - s = 1 everywhere
    # Returns of the kept transitions: rows 0-4, 5-7, 9-10 times 10. The last episode, cut by the end
    # of the file, counts in the mean but not in the range (CORL's return_reward_range).
    assert ds.last_episode_cut
    assert (ds.stats.return_min, ds.stats.return_max) == (100.0, 180.0)
    assert ds.stats.return_mean == pytest.approx((100 + 180 + 190) / 3)


def test_return_range_leaves_out_a_cut_last_episode() -> None:
    obs = np.zeros((4, 1))
    rewards = np.array([1.0, 2.0, 4.0, 10.0])  # episodes: 3, 4, 10 (the last one cut)
    s = make_dataset(obs, obs, rewards, [2, 3, 4], last_episode_cut=True).stats
    assert (s.return_min, s.return_max) == (3.0, 4.0)
    assert s.return_mean == pytest.approx(17 / 3) and s.n_episodes == 3
    whole = make_dataset(obs, obs, rewards, [2, 3, 4]).stats
    assert (whole.return_min, whole.return_max) == (3.0, 10.0)
    # a dataset that is one cut episode has no other return to offer
    only = make_dataset(obs, obs, rewards, [4], last_episode_cut=True).stats
    assert (only.return_min, only.return_max) == (17.0, 17.0)


def test_state_diff_skips_rows_without_a_successor() -> None:
    obs = np.array([[0.0], [1.0], [50.0]])
    next_obs = np.array([[1.0], [50.0], [53.0]])  # row 1's "successor" is the next episode's reset
    ds = make_dataset(obs, next_obs, np.ones(3), [2, 3], has_successor=np.array([True, False, True]))
    np.testing.assert_array_equal(ds.stats.state_diff, [2.0])  # |1 - 0| and |53 - 50|
    none = make_dataset(obs, next_obs, np.ones(3), [2, 3], has_successor=np.zeros(3, dtype=bool))
    with pytest.raises(DatasetError, match="^memory: field 'next_observations': no transition has a real successor"):
        none.stats


def test_d4rl_state_diff_leaves_out_the_reset_after_a_terminal(write_d4rl, raw_d4rl) -> None:
    obs = raw_d4rl["observations"].copy()
    obs[5:] += 100.0  # episode 2 starts far from where episode 1 ended at its terminal row 4
    ds = load(write_d4rl(observations=obs))
    np.testing.assert_array_equal(ds.has_successor, [1, 1, 1, 1, 0, 1, 1, 1, 1, 1])
    # kept rows 0-3, 5-7, 9-10 each move by exactly 1; row 4's jump of 101 to the reset is no step
    np.testing.assert_allclose(ds.stats.state_diff, np.ones(11))
    # with next_observations in the file every row's successor is real
    assert load(write_d4rl("given.hdf5", observations=obs, next_observations=obs + 1.0)).has_successor is None


def test_minari_cache_key_follows_metadata_json(minari_dataset: Path, isolated_roots: Path) -> None:
    load(minari_dataset).stats
    entries = isolated_roots / "cache" / "stats"
    assert len(list(entries.glob("*.json"))) == 1
    meta = minari_dataset / "data" / "metadata.json"
    data = json.loads(meta.read_text())
    meta.write_text(json.dumps({**data, "dataset_id": "raorl/walker2d/unit-v0"}))  # another id, other conventions
    load(minari_dataset).stats
    assert len(list(entries.glob("*.json"))) == 2


def test_stats_are_computed_once_per_object(write_d4rl, monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []
    real = dataset_mod.compute_stats
    monkeypatch.setattr(dataset_mod, "compute_stats", lambda ds: calls.append(1) or real(ds))
    ds = load(write_d4rl())
    assert ds.stats is ds.stats
    assert len(calls) == 1


def test_second_load_reads_the_disk_cache(write_d4rl, isolated_roots: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write_d4rl()
    first = load(path).stats
    (entry,) = (isolated_roots / "cache" / "stats").glob("*.json")
    assert json.loads(entry.read_text())["source"] == str(path)

    def no_compute(ds):
        raise AssertionError("statistics recomputed despite the cache")

    monkeypatch.setattr(dataset_mod, "compute_stats", no_compute)
    second = load(path).stats
    np.testing.assert_array_equal(second.state_diff, first.state_diff)
    np.testing.assert_array_equal(second.obs_std, first.obs_std)
    assert second.return_mean == first.return_mean


def test_changed_file_invalidates_the_cache(write_d4rl, raw_d4rl) -> None:
    path = write_d4rl()
    assert load(path).stats.return_max == 180.0
    write_d4rl(rewards=raw_d4rl["rewards"] * 2)
    st_ = path.stat()
    os.utime(path, ns=(st_.st_atime_ns, st_.st_mtime_ns + 10**9))  # same size: only the mtime tells
    assert load(path).stats.return_max == 360.0


def test_damaged_cache_entry_is_recomputed(write_d4rl, isolated_roots: Path) -> None:
    path = write_d4rl()
    expected = load(path).stats.return_mean
    (entry,) = (isolated_roots / "cache" / "stats").glob("*.json")
    entry.write_text("{not json")
    assert load(path).stats.return_mean == expected
    assert json.loads(entry.read_text())["stats"]["return_mean"] == expected


def test_in_memory_datasets_write_no_cache(isolated_roots: Path) -> None:
    ds = make_dataset(np.zeros((2, 1)), np.ones((2, 1)), np.ones(2), [2])
    assert ds.stats.n_transitions == 2
    assert not (isolated_roots / "cache" / "stats").exists()


def test_normalized_score_uses_d4rl_references(write_d4rl) -> None:
    ds = load(write_d4rl("hopper-medium-v2.hdf5"))
    np.testing.assert_allclose(ds.normalized_score(np.array([-20.272305, 3234.3])), [0.0, 100.0])
    assert ds.normalized_score(1607.013848) == pytest.approx(50.0)


def test_data_level_is_the_normalised_mean_return(write_d4rl) -> None:
    ds = load(write_d4rl("hopper-medium-v2.hdf5"))
    # returns 100, 180, 190 (mean 156.7): 100 * (156.667 + 20.272305) / 3254.572305
    assert ds.data_level == pytest.approx(100 * (470 / 3 + 20.272305) / 3254.572305)
    assert make_dataset(np.zeros((2, 1)), np.ones((2, 1)), np.ones(2), [2]).data_level is None


def test_normalized_score_without_references_raises() -> None:
    ds = make_dataset(np.zeros((2, 1)), np.ones((2, 1)), np.ones(2), [2])
    with pytest.raises(DatasetError, match="hand: field 'ref_min_score'"):
        ds.normalized_score(1.0)


def test_describe(write_d4rl) -> None:
    text = describe(load(write_d4rl("hopper-medium-v2.hdf5")))
    assert "transitions   10 in 3 episodes (1 terminal, 2 time-limited)" in text
    assert "obs / action  11 / 3" in text
    assert "environment   Hopper-v5" in text
    assert "return        min 100.0  mean 156.7  max 180.0" in text  # the cut last episode (190) left out
    # Normalised: 100 * (180 + 20.272305) / 3254.572305 = 6.15.
    assert "max 6.2" in text.splitlines()[6]
    assert "state diff    mean 1  min 1  max 1" in text
    assert text.rstrip().endswith("1., 1., 1.]")


def test_describe_without_references() -> None:
    text = describe(make_dataset(np.zeros((2, 1)), np.ones((2, 1)), np.ones(2), [2]))
    assert "normalised    n/a (no reference scores)" in text
