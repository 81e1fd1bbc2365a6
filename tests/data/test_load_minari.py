"""Minari reader and the load() dispatch: alignment against Minari's own API, ids, building, downloading."""

from __future__ import annotations

import shutil
import sys
import types
from pathlib import Path

import h5py
import minari
import numpy as np
import pytest

from raorl.data import DatasetError, load
from raorl.data.minari_io import local_minari_ids, read_minari


def minari_episodes(minari_id: str) -> list:
    return list(minari.load_dataset(minari_id).iterate_episodes())


def test_transitions_match_minaris_own_episodes(minari_dataset: Path, minari_id: str) -> None:
    ds = load(minari_id)
    episodes = minari_episodes(minari_id)
    assert len(ds.episode_starts) == len(episodes) == 5
    for start, end, ep in zip(ds.episode_starts, ds.episode_ends, episodes, strict=True):
        steps = len(ep.actions)
        assert end - start == steps
        np.testing.assert_array_equal(ds.observations[start:end], ep.observations[:-1].astype(np.float32))
        # The next state of the last step is the episode's final observation, never the next reset.
        np.testing.assert_array_equal(ds.next_observations[start:end], ep.observations[1:].astype(np.float32))
        np.testing.assert_array_equal(ds.actions[start:end], ep.actions)
        np.testing.assert_array_equal(ds.rewards[start:end], ep.rewards.astype(np.float32))
        np.testing.assert_array_equal(ds.next_actions[start:end - 1], ep.actions[1:])
        np.testing.assert_array_equal(ds.next_actions[end - 1], ep.actions[-1])
        np.testing.assert_array_equal(ds.terminals[start:end], ep.terminations)
        np.testing.assert_array_equal(ds.timeouts[start:end], ep.truncations & ~ep.terminations)


def test_terminations_and_truncations(minari_dataset: Path, minari_id: str) -> None:
    ds = load(minari_id)
    # Fixture layout: terminal, truncated, terminal, truncated, unfinished (closed as truncated).
    last = ds.episode_ends - 1
    np.testing.assert_array_equal(ds.terminals[last], [1, 0, 1, 0, 0])
    np.testing.assert_array_equal(ds.timeouts[last], [0, 1, 0, 1, 1])
    assert ds.terminals.sum() == 2 and ds.timeouts.sum() == 3


def test_metadata_gives_env_and_reference_scores(minari_dataset: Path, minari_id: str) -> None:
    ds = load(minari_id)
    assert ds.env_id == "Hopper-v5"
    # Minari metadata wins over the D4RL hopper references.
    assert (ds.ref_min_score, ds.ref_max_score) == (-1.0, 10.0)
    np.testing.assert_allclose(ds.normalized_score(np.array([-1.0, 10.0, 4.5])), [0.0, 100.0, 50.0])
    assert ds.name == minari_id
    assert ds.source == str(minari_dataset / "data" / "main_data.hdf5")


def test_d4rl_references_when_metadata_has_none(minari_dataset: Path, minari_id: str) -> None:
    import json

    meta = minari_dataset / "data" / "metadata.json"
    data = json.loads(meta.read_text())
    del data["ref_min_score"], data["ref_max_score"]
    meta.write_text(json.dumps(data))
    ds = load(minari_id)
    assert ds.ref_min_score == pytest.approx(-20.272305) and ds.ref_max_score == pytest.approx(3234.3)


def test_episode_without_any_flag_counts_as_cut_short(minari_dataset: Path, minari_id: str) -> None:
    with h5py.File(minari_dataset / "data" / "main_data.hdf5", "a") as f:
        f["episode_4/truncations"][-1] = False
    ds = load(minari_id)
    assert ds.timeouts[-1] == 1 and ds.terminals[-1] == 0


def test_terminal_rows_keep_their_real_successor_in_the_state_difference(minari_dataset: Path,
                                                                           minari_id: str) -> None:
    ds = load(minari_id)
    assert ds.has_successor is None and ds.terminals.sum() == 2  # Minari stores T + 1 states per episode
    diff = np.abs(ds.next_observations.astype(np.float64) - ds.observations.astype(np.float64)).mean(axis=0)
    np.testing.assert_array_equal(ds.stats.state_diff, diff.astype(np.float32))


def test_return_range_leaves_out_the_unfinished_last_episode(minari_dataset: Path, minari_id: str) -> None:
    ds = load(minari_id)
    returns = np.add.reduceat(ds.rewards.astype(np.float64), ds.episode_starts)
    # the 5-step last episode is flagged truncated (Minari closes it so), but the time limit is 30 steps
    assert ds.episode_ends[-1] - ds.episode_starts[-1] == 5 and ds.last_episode_cut
    assert returns[-1] < returns[:-1].min()  # so leaving it out moves return_min
    assert (ds.stats.return_min, ds.stats.return_max) == (returns[:-1].min(), returns[:-1].max())
    assert ds.stats.return_mean == pytest.approx(returns.mean())
    with h5py.File(minari_dataset / "data" / "main_data.hdf5", "a") as f:
        f["episode_4/terminations"][-1], f["episode_4/truncations"][-1] = True, False
    assert not load(minari_id).last_episode_cut


def test_folder_copied_elsewhere_keeps_the_id_in_its_metadata(minari_dataset: Path, tmp_path: Path) -> None:
    folder = tmp_path / "copies" / "some-folder"
    shutil.copytree(minari_dataset, folder)
    ds = load(folder)
    assert ds.name == str(folder) and ds.dataset_id == "raorl/hopper/unit-v0"
    assert (ds.spec.source, ds.spec.family) == ("minari", "hopper")


@pytest.mark.parametrize("which", ["dataset", "data"])
def test_load_by_folder(minari_dataset: Path, which: str) -> None:
    folder = minari_dataset if which == "dataset" else minari_dataset / "data"
    ds = load(folder)
    assert ds.name == str(folder)
    assert len(ds.rewards) == 111


def test_minari_root_is_respected(minari_dataset: Path, minari_id: str, tmp_path: Path,
                                  monkeypatch: pytest.MonkeyPatch) -> None:
    assert local_minari_ids() == [minari_id]
    elsewhere = tmp_path / "other_root"
    shutil.move(str(tmp_path / "minari"), elsewhere)
    with pytest.raises(DatasetError, match="unknown dataset id"):
        load(minari_id)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(elsewhere))
    assert len(load(minari_id).rewards) == 111


def test_missing_local_id_is_built_on_first_use(minari_template: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    built: list[str] = []

    def build_dataset(dataset_id: str) -> Path:
        built.append(dataset_id)
        target = tmp_path / "minari" / dataset_id
        shutil.copytree(minari_template, target)
        return target

    monkeypatch.setitem(sys.modules, "raorl.data.build", types.SimpleNamespace(build_dataset=build_dataset))
    ds = load("raorl/hopper/medium-v0")
    assert built == ["raorl/hopper/medium-v0"]
    assert "building raorl/hopper/medium-v0 (first use), cached in" in capsys.readouterr().err
    assert len(ds.rewards) == 111
    load("raorl/hopper/medium-v0")  # now present: not built again
    assert built == ["raorl/hopper/medium-v0"]


def test_build_false_does_not_build(monkeypatch: pytest.MonkeyPatch) -> None:
    def build_dataset(dataset_id: str) -> None:
        raise AssertionError("must not build")

    monkeypatch.setitem(sys.modules, "raorl.data.build", types.SimpleNamespace(build_dataset=build_dataset))
    with pytest.raises(DatasetError, match="unknown dataset id 'raorl/hopper/medium-v0'.*build=True"):
        load("raorl/hopper/medium-v0", build=False)


def test_download_true_fetches_with_minari(minari_template: Path, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    def download_dataset(dataset_id: str) -> None:
        shutil.copytree(minari_template, tmp_path / "minari" / dataset_id)

    monkeypatch.setattr(minari, "download_dataset", download_dataset)
    assert len(load("mujoco/hopper/simple-v0", download=True).rewards) == 111


def test_download_without_network_says_where_files_go(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def download_dataset(dataset_id: str) -> None:
        raise ConnectionError("no network")

    monkeypatch.setattr(minari, "download_dataset", download_dataset)
    with pytest.raises(DatasetError) as err:
        load("mujoco/hopper/medium-v0", download=True)
    message = str(err.value)
    assert "mujoco/hopper/medium-v0" in message and "no network" in message
    assert str(tmp_path / "minari" / "mujoco" / "hopper" / "medium-v0") in message


def test_missing_minari_id_without_download(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(minari, "download_dataset", lambda dataset_id: pytest.fail("must not download"))
    with pytest.raises(DatasetError, match="unknown dataset id 'mujoco/hopper/medium-v0'.*download=True"):
        load("mujoco/hopper/medium-v0")


def test_read_minari_on_a_folder_without_dataset(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="no Minari dataset"):
        read_minari(tmp_path)
