"""D4RL hdf5 reader: values, next-state alignment, terminals versus timeouts, name resolution."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raorl.data import DatasetError, load
from raorl.data.d4rl import d4rl_file_names, local_d4rl_names, read_d4rl
from raorl.data.registry import REF_SCORES


def qlearning_reference(raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """d4rl.qlearning_dataset(terminate_on_end=False) with explicit timeouts, written as the plain loop."""
    out: dict[str, list] = {"observations": [], "actions": [], "next_observations": [], "rewards": [], "terminals": []}
    for i in range(len(raw["rewards"]) - 1):
        if raw["timeouts"][i]:
            continue
        out["observations"].append(raw["observations"][i])
        out["actions"].append(raw["actions"][i])
        out["next_observations"].append(raw["observations"][i + 1])
        out["rewards"].append(raw["rewards"][i])
        out["terminals"].append(raw["terminals"][i])
    return {k: np.array(v, dtype=np.float32) for k, v in out.items()}


def test_transitions_follow_qlearning_dataset(write_d4rl, raw_d4rl) -> None:
    ds = load(write_d4rl())
    # Rows 8 (timeout) and 11 (last row of the file) have no successor and are dropped.
    kept = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 10])
    np.testing.assert_array_equal(ds.observations, raw_d4rl["observations"][kept].astype(np.float32))
    np.testing.assert_array_equal(ds.next_observations, raw_d4rl["observations"][kept + 1].astype(np.float32))
    np.testing.assert_array_equal(ds.rewards, 10.0 * kept)
    np.testing.assert_array_equal(ds.terminals, [0, 0, 0, 0, 1, 0, 0, 0, 0, 0])
    # Episode 2 is cut by its timeout, episode 3 by the end of the file.
    np.testing.assert_array_equal(ds.timeouts, [0, 0, 0, 0, 0, 0, 0, 1, 0, 1])
    np.testing.assert_array_equal(ds.episode_starts, [0, 5, 8])
    np.testing.assert_array_equal(ds.episode_ends, [5, 8, 10])
    ref = qlearning_reference(raw_d4rl)
    for key, value in ref.items():
        np.testing.assert_array_equal(getattr(ds, key), value, err_msg=key)


def test_next_actions_stay_inside_episodes(write_d4rl, raw_d4rl) -> None:
    ds = load(write_d4rl())
    actions = raw_d4rl["actions"]
    # Inside an episode: the next row's action. Row 7's next state is the dropped timeout row 8 and
    # row 10's the dropped last row 11: their actions are in the file. Only the terminal row 4 has none.
    expected_rows = np.array([1, 2, 3, 4, 4, 6, 7, 8, 10, 11])
    np.testing.assert_array_equal(ds.next_actions, actions[expected_rows])


def test_next_action_of_the_row_before_a_dropped_timeout_row(write_d4rl, raw_d4rl) -> None:
    ds = load(write_d4rl())
    # kept row 7 is transition 7; its successor is the timeout row 8, dropped for having no successor itself
    np.testing.assert_array_equal(ds.next_observations[7], raw_d4rl["observations"][8].astype(np.float32))
    np.testing.assert_array_equal(ds.next_actions[7], raw_d4rl["actions"][8])
    # with next_observations the timeout row is kept and is the episode's own last transition
    given = load(write_d4rl("given.hdf5", next_observations=raw_d4rl["observations"] + 0.5))
    np.testing.assert_array_equal(given.next_actions[7], raw_d4rl["actions"][8])
    np.testing.assert_array_equal(given.next_actions[8], raw_d4rl["actions"][8])


def test_last_episode_cut_by_the_file_end_or_an_early_timeout(write_d4rl, raw_d4rl) -> None:
    assert load(write_d4rl()).last_episode_cut  # rows 9-11 have no end flag
    timeouts = raw_d4rl["timeouts"].copy()
    timeouts[11] = True  # 3 steps, far below Hopper-v5's 1000-step limit: a budget ran out
    assert load(write_d4rl("hopper-early.hdf5", timeouts=timeouts)).last_episode_cut
    terminals = raw_d4rl["terminals"].copy()
    terminals[11] = True
    assert not load(write_d4rl("hopper-ended.hdf5", terminals=terminals)).last_episode_cut
    # without a known time limit a timeout is taken at its word
    assert not load(write_d4rl("mystery.hdf5", timeouts=timeouts)).last_episode_cut


def test_next_observations_key_keeps_every_row(write_d4rl, raw_d4rl) -> None:
    successor = raw_d4rl["observations"] + 0.5  # distinguishable from the following row
    ds = load(write_d4rl(next_observations=successor))
    assert len(ds.rewards) == 12
    np.testing.assert_array_equal(ds.next_observations, successor.astype(np.float32))
    np.testing.assert_array_equal(ds.episode_ends, [5, 9, 12])
    np.testing.assert_array_equal(np.flatnonzero(ds.timeouts), [8, 11])
    np.testing.assert_array_equal(np.flatnonzero(ds.terminals), [4])


def test_terminal_wins_over_timeout_on_the_same_row(write_d4rl, raw_d4rl) -> None:
    timeouts = raw_d4rl["timeouts"].copy()
    timeouts[4] = True
    ds = load(write_d4rl(timeouts=timeouts, next_observations=raw_d4rl["observations"]))
    assert ds.terminals[4] == 1 and ds.timeouts[4] == 0


def test_arrays_are_float32_and_read_only(write_d4rl) -> None:
    ds = load(write_d4rl())
    for key in ("observations", "actions", "rewards", "next_observations", "next_actions", "terminals", "timeouts"):
        value = getattr(ds, key)
        assert value.dtype == np.float32, key
        assert not value.flags.writeable, key
    with pytest.raises(ValueError):
        ds.observations[0, 0] = 1.0


def test_env_and_reference_scores_from_the_family(write_d4rl) -> None:
    ds = load(write_d4rl("hopper_medium-v2.hdf5"))
    assert ds.env_id == "Hopper-v5"
    assert (ds.ref_min_score, ds.ref_max_score) == REF_SCORES["hopper"]
    unknown = load(write_d4rl("mystery.hdf5"))
    assert unknown.env_id is None and unknown.ref_min_score is None


def test_column_vectors_are_accepted(write_d4rl, raw_d4rl) -> None:
    ds = load(write_d4rl(rewards=raw_d4rl["rewards"][:, None], terminals=raw_d4rl["terminals"][:, None]))
    np.testing.assert_array_equal(ds.terminals, [0, 0, 0, 0, 1, 0, 0, 0, 0, 0])


def test_d4rl_file_names() -> None:
    assert d4rl_file_names("hopper-medium-replay-v2") == [
        "hopper_medium_replay-v2.hdf5", "hopper-medium-replay-v2.hdf5"]
    assert d4rl_file_names("custom") == ["custom.hdf5"]
    assert d4rl_file_names("hopper-medium-v0") == ["hopper_medium-v0.hdf5", "hopper_medium.hdf5",
                                                   "hopper-medium-v0.hdf5"]


@pytest.mark.parametrize(("file_name", "dataset_id"), [
    ("hopper_medium.hdf5", "hopper-medium-v0"),  # D4RL v0's own, unversioned name
    ("hopper_medium_replay.hdf5", "hopper-medium-replay-v0"),
    ("hopper_medium-v2.hdf5", "hopper-medium-v2"),
    ("my-data.hdf5", "my-data"),
    ("my_data.hdf5", "my_data"),
])
def test_every_listed_d4rl_name_loads(file_name: str, dataset_id: str, write_d4rl) -> None:
    path = write_d4rl(f"d4rl/{file_name}")
    assert local_d4rl_names() == [dataset_id]
    assert load(dataset_id).source == str(path)


@pytest.mark.parametrize("file_name", ["hopper_medium_replay-v2.hdf5", "hopper-medium-replay-v2.hdf5"])
def test_d4rl_names_resolve_in_the_d4rl_folder(file_name: str, write_d4rl) -> None:
    path = write_d4rl(f"d4rl/{file_name}")  # the fixture's D4RL_DATASET_DIR is tmp_path/d4rl
    ds = load("hopper-medium-replay-v2")
    assert ds.name == "hopper-medium-replay-v2"
    assert ds.source == str(path)
    assert ds.env_id == "Hopper-v5"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(flags=st.lists(st.sampled_from(["", "terminal", "timeout"]), min_size=2, max_size=30),
       seed=st.integers(0, 2**16))
def test_matches_the_reference_loop_for_any_episode_layout(flags: list[str], seed: int, tmp_path: Path) -> None:
    rng = np.random.default_rng(seed)
    n = len(flags)
    raw = {
        "observations": rng.normal(size=(n, 4)),
        "actions": rng.normal(size=(n, 2)),
        "rewards": rng.normal(size=n),
        "terminals": np.array([f == "terminal" for f in flags]),
        "timeouts": np.array([f == "timeout" for f in flags]),
    }
    ref = qlearning_reference(raw)
    path = tmp_path / "layout.hdf5"
    with h5py.File(path, "w") as f:
        for key, value in raw.items():
            f.create_dataset(key, data=value)
    if len(ref["rewards"]) == 0:
        with pytest.raises(DatasetError, match="timeouts"):
            read_d4rl(path)
        return
    ds = read_d4rl(path)
    for key, value in ref.items():
        np.testing.assert_array_equal(getattr(ds, key), value, err_msg=key)
    # Every episode ends where the raw data ended one (or where the next row was dropped).
    ends = ds.episode_ends - 1
    assert np.all((ds.terminals[ends] + ds.timeouts[ends]) == 1)
    inner = np.setdiff1d(np.arange(len(ds.rewards)), ends)
    assert not ds.terminals[inner].any() and not ds.timeouts[inner].any()
