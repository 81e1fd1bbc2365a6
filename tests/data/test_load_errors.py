"""Every kind of bad input raises DatasetError naming the file and the field; corrupted files never load."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raorl.data import DatasetError, TransitionDataset, load
from raorl.data.d4rl import REQUIRED_KEYS

SMALL = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


# ----------------------------------------------------------------------------------------------- D4RL


def test_missing_file(tmp_path: Path, raises) -> None:
    with raises(tmp_path / "nope.hdf5", None, "file not found"):
        load(tmp_path / "nope.hdf5")
    with raises(tmp_path / "nope.hdf5", None, "file not found"):
        load(str(tmp_path / "nope.hdf5"))


def test_unknown_id_lists_the_known_ones(tmp_path: Path, write_d4rl) -> None:
    write_d4rl("d4rl/walker2d_expert-v2.hdf5")
    (tmp_path / "minari" / "mujoco" / "ant" / "expert-v0" / "data").mkdir(parents=True)
    (tmp_path / "minari" / "mujoco" / "ant" / "expert-v0" / "data" / "metadata.json").write_text("{}")
    with pytest.raises(DatasetError) as err:
        load("nonexistent-medium-v2")
    message = str(err.value)
    assert message.startswith("unknown dataset id 'nonexistent-medium-v2'; known: ")
    levels = "random|medium|expert|medium-replay|medium-expert"
    assert f"raorl/<hopper|halfcheetah|walker2d>/<{levels}>[-small]-v0" in message
    assert "(built on first use), mujoco/ant/expert-v0, walker2d-expert-v2; " in message
    assert str(tmp_path / "d4rl" / "nonexistent_medium-v2.hdf5") in message


@pytest.mark.parametrize("key", REQUIRED_KEYS)
def test_missing_key(write_d4rl, key: str, raises) -> None:
    path = write_d4rl(drop=(key,))
    with raises(path, key, "missing"):
        load(path)


@pytest.mark.parametrize("key", ["actions", "rewards", "terminals", "timeouts", "next_observations"])
def test_arrays_of_different_lengths(write_d4rl, raw_d4rl, key: str, raises) -> None:
    value = raw_d4rl.get(key, raw_d4rl["observations"])[:-1]
    path = write_d4rl(**{key: value})
    with raises(path, key, "has 11 rows", "'observations' has 12"):
        load(path)


@pytest.mark.parametrize("key", ["observations", "actions", "rewards", "next_observations", "terminals"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_or_inf_names_field_and_row(write_d4rl, raw_d4rl, key: str, bad: float, raises) -> None:
    value = raw_d4rl.get(key, raw_d4rl["observations"]).astype(np.float64)
    value[7] = bad
    path = write_d4rl(**{key: value})
    with raises(path, key, "NaN or inf at row 7"):
        load(path)


@pytest.mark.parametrize("shape", [(12,), (12, 11, 1), (12, 0)])
def test_observations_must_be_2d(write_d4rl, shape: tuple[int, ...], raises) -> None:
    path = write_d4rl("data.hdf5", observations=np.zeros(shape))
    with raises(path, "observations", "expected a non-empty"):
        load(path)


def test_scalar_observations(write_d4rl, raises) -> None:
    path = write_d4rl("data.hdf5", observations=np.float64(1.0))
    with raises(path, "observations", "expected a non-empty"):
        load(path)


def test_observation_size_must_match_the_environment(write_d4rl, raw_d4rl, raises) -> None:
    path = write_d4rl("hopper-medium-v2.hdf5", observations=raw_d4rl["observations"][:, :10])
    with raises(path, "observations", r"size \(10,\)", "Hopper-v5", r"\(11,\)"):
        load(path)


def test_action_size_must_match_the_environment(write_d4rl, raw_d4rl, raises) -> None:
    path = write_d4rl("walker2d-medium-v2.hdf5", observations=np.zeros((12, 17)), actions=raw_d4rl["actions"][:, :2])
    with raises(path, "actions", r"size \(2,\)", "Walker2d-v5", r"\(6,\)"):
        load(path)


@pytest.mark.parametrize("value", [np.array([b"a"] * 12), np.zeros(12, dtype=np.complex64)])
def test_dtype_that_cannot_be_cast(write_d4rl, value: np.ndarray, raises) -> None:
    path = write_d4rl(rewards=value)
    with raises(path, "rewards", "cannot be cast to float32"):
        load(path)


def test_flags_must_be_zero_or_one(write_d4rl, raises) -> None:
    path = write_d4rl(terminals=np.full(12, 0.5))
    with raises(path, "terminals", "0/1"):
        load(path)


@pytest.mark.parametrize("key", ["rewards", "terminals", "timeouts"])
def test_per_row_columns_of_two_values(write_d4rl, raw_d4rl, key: str, raises) -> None:
    path = write_d4rl(**{key: np.stack([raw_d4rl[key], raw_d4rl[key]], axis=1)})
    with raises(path, key, r"shape \(12, 2\), expected one value per row"):
        load(path)


def test_nothing_left_after_dropping_timeouts(write_d4rl, raises) -> None:
    path = write_d4rl(timeouts=np.ones(12, dtype=bool))
    with raises(path, "timeouts", "no transitions left"):
        load(path)


def test_truncated_file(write_d4rl, raises) -> None:
    path = write_d4rl()
    path.write_bytes(path.read_bytes()[:1500])
    with raises(path, None, "cannot be opened as HDF5"):
        load(path)


def test_not_an_hdf5_file(tmp_path: Path, raises) -> None:
    path = tmp_path / "garbage.hdf5"
    path.write_bytes(b"definitely not hdf5" * 100)
    with raises(path, None, "cannot be opened as HDF5"):
        load(path)


def test_unsupported_file_type(tmp_path: Path, raises) -> None:
    path = tmp_path / "data.csv"
    path.write_text("1,2,3")
    with raises(path, None, "not a dataset file"):
        load(path)


def test_folder_without_a_dataset(tmp_path: Path, raises) -> None:
    with raises(tmp_path, None, "holds no Minari dataset"):
        load(tmp_path)


# --------------------------------------------------------------------------------------------- Minari


def edit_metadata(dataset: Path, **changes) -> Path:
    meta = dataset / "data" / "metadata.json"
    meta.write_text(json.dumps({**json.loads(meta.read_text()), **changes}))
    return meta


def test_dict_observation_space_in_metadata(minari_dataset: Path, raises) -> None:
    space = json.dumps({"type": "Dict", "subspaces": {}})
    meta = edit_metadata(minari_dataset, observation_space=space)
    with raises(meta, "observation_space", "Dict spaces are not supported"):
        load(minari_dataset)


def test_nested_observations_on_disk(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    with h5py.File(main, "a") as f:
        del f["episode_0/observations"]
        f.create_dataset("episode_0/observations/position", data=np.zeros((27, 3)))
    with raises(main, "episode_0/observations", "is a group"):
        load(minari_dataset)


def test_unsupported_storage_format(minari_dataset: Path, raises) -> None:
    meta = edit_metadata(minari_dataset, data_format="arrow")
    with raises(meta, "data_format", "'arrow'"):
        load(minari_dataset)


def test_broken_metadata_json(minari_dataset: Path, raises) -> None:
    meta = minari_dataset / "data" / "metadata.json"
    meta.write_text("{broken")
    with raises(meta, None, "not readable JSON"):
        load(minari_dataset)


def test_episode_count_differs_from_metadata(minari_dataset: Path, raises) -> None:
    meta = edit_metadata(minari_dataset, total_episodes=6)
    with raises(meta, "total_episodes", "says 6", "holds 5"):
        load(minari_dataset)


def test_step_count_differs_from_metadata(minari_dataset: Path, raises) -> None:
    meta = edit_metadata(minari_dataset, total_steps=112)
    with raises(meta, "total_steps", "says 112", "holds 111 steps"):
        load(minari_dataset)


@pytest.mark.parametrize("seed", ["abc", 1.5, np.float64(2.0)])
def test_episode_seed_that_is_not_an_integer(minari_dataset: Path, seed, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    with h5py.File(main, "a") as f:
        f["episode_3"].attrs["seed"] = seed
    with raises(main, "episode_3/seed", "expected an integer or None"):
        load(minari_dataset)


def test_metadata_time_limit_that_is_not_a_count(minari_dataset: Path, raises) -> None:
    meta = minari_dataset / "data" / "metadata.json"
    spec = json.loads(json.loads(meta.read_text())["env_spec"])
    edit_metadata(minari_dataset, env_spec=json.dumps({**spec, "max_episode_steps": "long"}))
    with raises(meta, "env_spec", "max_episode_steps is 'long'"):
        load(minari_dataset)


def test_missing_main_file(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    main.unlink()
    with raises(main, None, "file not found"):
        load(minari_dataset)


def test_truncated_main_file(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    main.write_bytes(main.read_bytes()[:-100])
    with raises(main, None, "cannot be opened as HDF5"):
        load(minari_dataset)


def replace(main: Path, key: str, value: np.ndarray) -> None:
    with h5py.File(main, "a") as f:
        del f[key]
        f.create_dataset(key, data=value)


def test_observations_must_have_one_more_row_than_actions(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    replace(main, "episode_1/observations", np.zeros((30, 11)))
    with raises(main, "episode_1/observations", r"shape \(30, 11\)", r"expected \(31, obs_dim\)"):
        load(minari_dataset)


def test_missing_episode_key(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    with h5py.File(main, "a") as f:
        del f["episode_2/rewards"]
    with raises(main, "episode_2/rewards", "missing"):
        load(minari_dataset)


def test_reward_length_mismatch(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    replace(main, "episode_2/rewards", np.zeros(19))
    with raises(main, "episode_2/rewards", r"expected \(20,\)"):
        load(minari_dataset)


def test_termination_before_the_last_step(minari_dataset: Path, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    with h5py.File(main, "a") as f:
        f["episode_1/terminations"][3] = True
    with raises(main, "episode_1/terminations", "set at step 3"):
        load(minari_dataset)


@pytest.mark.parametrize(("key", "bad_step"), [("actions", 3), ("observations", 30), ("rewards", 0)])
def test_nan_in_an_episode_names_episode_and_step(minari_dataset: Path, key: str, bad_step: int, raises) -> None:
    main = minari_dataset / "data" / "main_data.hdf5"
    with h5py.File(main, "a") as f:
        f[f"episode_1/{key}"][bad_step] = np.nan
    with raises(main, f"episode_1/{key}", f"NaN or inf at step {bad_step}"):
        load(minari_dataset)


def test_minari_observation_size_must_match_the_environment(minari_dataset: Path, raises) -> None:
    meta = minari_dataset / "data" / "metadata.json"
    spec = json.loads(json.loads(meta.read_text())["env_spec"])
    edit_metadata(minari_dataset, env_spec=json.dumps({**spec, "id": "Walker2d-v5"}))
    with raises(minari_dataset / "data" / "main_data.hdf5", "observations", "Walker2d-v5"):
        load(minari_dataset)


def test_non_numeric_reference_score(minari_dataset: Path, raises) -> None:
    meta = edit_metadata(minari_dataset, ref_max_score="lots")
    with raises(meta, "ref_max_score", "finite number"):
        load(minari_dataset)


# ------------------------------------------------------------------------------ direct construction


def valid_fields(n: int = 4) -> dict:
    return dict(
        observations=np.zeros((n, 2)), actions=np.zeros((n, 1)), rewards=np.zeros(n),
        next_observations=np.zeros((n, 2)), next_actions=np.zeros((n, 1)), terminals=np.zeros(n),
        timeouts=np.zeros(n), episode_starts=np.array([0, 2]), episode_ends=np.array([2, n]),
        env_id=None, ref_min_score=None, ref_max_score=None, name="memory", source="memory",
    )


@pytest.mark.parametrize(("change", "field"), [
    ({"episode_ends": np.array([2, 3])}, "episode_ends"),
    ({"episode_starts": np.array([0, 1])}, "episode_ends"),
    ({"next_observations": np.zeros((4, 3))}, "next_observations"),
    ({"rewards": np.array([0.0, np.nan, 0.0, 0.0])}, "rewards"),
    ({"timeouts": np.array([0.0, 2.0, 0.0, 0.0])}, "timeouts"),
    ({"actions": np.array([["a"], ["b"], ["c"], ["d"]])}, "actions"),
    ({"has_successor": np.ones(3, dtype=bool)}, "has_successor"),
    ({"has_successor": np.ones(4)}, "has_successor"),
])
def test_constructor_validates(change: dict, field: str, raises) -> None:
    with raises("memory", field):
        TransitionDataset(**{**valid_fields(), **change})


# ------------------------------------------------------------------- property tests: corrupted files


@SMALL
@given(data=st.data())
def test_truncated_bytes_never_load(data: st.DataObject, write_d4rl, raises) -> None:
    path = write_d4rl("data.hdf5")
    blob = path.read_bytes()
    cut = data.draw(st.integers(0, len(blob) - 1), label="cut")
    path.write_bytes(blob[:cut])
    with raises(path, None):
        load(path)


@SMALL
@given(
    key=st.sampled_from(["observations", "actions", "rewards", "next_observations", "terminals", "timeouts"]),
    row=st.integers(0, 11), col=st.integers(0, 10), bad=st.sampled_from([np.nan, np.inf, -np.inf]),
)
def test_injected_nan_never_loads(write_d4rl, raw_d4rl, key: str, row: int, col: int, bad: float, raises) -> None:
    value = raw_d4rl.get(key, raw_d4rl["observations"]).astype(np.float64)
    if value.ndim == 2:
        value[row, col % value.shape[1]] = bad
    else:
        value[row] = bad
    path = write_d4rl("data.hdf5", **{key: value})
    with raises(path, key, f"NaN or inf at row {row}"):
        load(path)


@SMALL
@given(key=st.sampled_from(["actions", "rewards", "terminals", "timeouts", "next_observations"]),
       length=st.integers(0, 20).filter(lambda n: n != 12))
def test_mismatched_lengths_never_load(write_d4rl, raw_d4rl, key: str, length: int, raises) -> None:
    base = raw_d4rl.get(key, raw_d4rl["observations"])
    value = np.resize(base, (length, *base.shape[1:]))
    path = write_d4rl("data.hdf5", **{key: value})
    with raises(path, key, f"has {length} rows"):
        load(path)


@SMALL
@given(episode=st.integers(0, 4), key=st.sampled_from(["observations", "actions", "rewards"]),
       step=st.integers(0, 40), bad=st.sampled_from([np.nan, np.inf]))
def test_injected_nan_in_minari_never_loads(minari_template: Path, isolated_roots: Path, episode: int, key: str,
                                            step: int, bad: float, raises) -> None:
    target = isolated_roots / "minari" / "nan-case"
    shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(minari_template, target)
    main = target / "data" / "main_data.hdf5"
    with h5py.File(main, "a") as f:
        dset = f[f"episode_{episode}/{key}"]
        step %= dset.shape[0]
        dset[step] = bad
    with raises(main, f"episode_{episode}/{key}", f"NaN or inf at step {step}"):
        load(target)


@SMALL
@given(data=st.data())
def test_truncated_minari_file_never_loads(data: st.DataObject, minari_template: Path, isolated_roots: Path, raises) -> None:
    target = isolated_roots / "minari" / "cut-case"
    shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(minari_template, target)
    main = target / "data" / "main_data.hdf5"
    blob = main.read_bytes()
    main.write_bytes(blob[: data.draw(st.integers(0, len(blob) - 1), label="cut")])
    with raises(main, None):
        load(target)


@SMALL
@given(data=st.data(), minari_file=st.booleans())
def test_overwritten_bytes_give_a_dataset_error_or_a_valid_dataset(data: st.DataObject, minari_file: bool,
                                                                   write_d4rl, minari_template: Path,
                                                                   isolated_roots: Path) -> None:
    # Without checksums some damage only changes values, and such a file still passes every check;
    # what must never happen is any exception other than DatasetError.
    if minari_file:
        target = isolated_roots / "minari" / "noise-case"
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(minari_template, target)
        path = target / "data" / "main_data.hdf5"
    else:
        target = path = write_d4rl("data.hdf5")
    blob = bytearray(path.read_bytes())
    for _ in range(data.draw(st.integers(1, 3), label="patches")):
        at = data.draw(st.integers(0, len(blob) - 16), label="at")
        blob[at:at + 16] = data.draw(st.binary(min_size=16, max_size=16), label="bytes")
    path.write_bytes(bytes(blob))
    try:
        ds = load(target)
    except DatasetError as e:
        assert str(e).startswith(str(path))
    else:
        assert ds.stats.n_transitions == len(ds.rewards)


def test_value_beyond_float32_range(write_d4rl, raw_d4rl, raises) -> None:
    rewards = raw_d4rl["rewards"].copy()
    rewards[3] = 1e300  # finite as float64, inf as float32
    path = write_d4rl(rewards=rewards)
    with raises(path, "rewards", "NaN or inf at transition 3", "float32's range"):
        load(path)
