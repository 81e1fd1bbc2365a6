"""AntMaze and Adroit data in both layouts, D4RL hdf5 and Minari, written here: loading, layout errors,
D4RL's relabelled rewards, CORL's reward conventions in a run's config, and what `raorl data info` shows."""

from __future__ import annotations

import json
import re
import shutil
import warnings
from pathlib import Path

import gymnasium as gym
import gymnasium_robotics
import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raorl import cli
from raorl.data import DatasetError, describe, load
from raorl.data.antmaze.summary import coverage, frame_of, relabel, success_rate, upright_at_end
from raorl.data.d4rl import local_d4rl_names
from raorl.data.registry import D4RL_URLS
from raorl.data.spec import parse as parse_spec
from raorl.envs.antmaze import nominal_goal
from raorl.envs.maze import MAZES, Frame

SMALL = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
ANTMAZE_ID, PEN_ID = "D4RL/antmaze/umaze-v1", "D4RL/pen/human-v2"
GYM_FRAME = Frame(MAZES["umaze"], d4rl=False)


ROWS = 12  # the write_d4rl fixture's file: 12 rows, a terminal at row 4 and a timeout at row 8


def sized(obs_dim: int, act_dim: int) -> dict[str, np.ndarray]:
    """Observations and actions of the write_d4rl fixture's file, at another task's sizes."""
    rows = np.arange(ROWS, dtype=np.float64)[:, None]
    return {"observations": rows + np.arange(obs_dim) / 100.0,
            "actions": np.clip(-(rows + np.arange(act_dim) / 100.0) / 20.0, -1, 1).astype(np.float32)}


def antmaze_arrays(n_goal_rows: int = ROWS) -> dict[str, np.ndarray]:
    """AntMaze's sizes, with one commanded goal per row (``infos/goal``)."""
    return {**sized(29, 8), "infos/goal": np.tile([0.5, 8.0], (n_goal_rows, 1))}


# ------------------------------------------------------------------------------------- D4RL layout


def test_d4rl_antmaze_file(write_d4rl, raw_d4rl) -> None:
    ds = load(write_d4rl("antmaze-umaze-v2.hdf5", **antmaze_arrays()))
    assert ds.env_id == "raorl/antmaze-umaze-v2" and ds.observations.shape == (10, 29)
    assert (ds.ref_min_score, ds.ref_max_score) == (0.0, 1.0)
    # D4RL's rewards as they are; qlearning_dataset's rows (the timeout row 8 and the last row dropped)
    np.testing.assert_array_equal(ds.rewards, raw_d4rl["rewards"][[0, 1, 2, 3, 4, 5, 6, 7, 9, 10]])
    assert ds.normalized_score(1.0) == pytest.approx(100.0)


@pytest.mark.parametrize("given_next", [False, True])
def test_d4rl_antmaze_terminals_near_the_goal_do_not_end_the_episode(write_d4rl, given_next: bool) -> None:
    arrays = antmaze_arrays()
    terminals = np.zeros(ROWS, dtype=bool)
    terminals[2:5] = True  # the ant lingers at the goal for three steps; its trajectory runs on to row 8
    extra = {"next_observations": arrays["observations"] + 0.5} if given_next else {}
    ds = load(write_d4rl("antmaze-umaze-v2.hdf5", **arrays, terminals=terminals, **extra))
    obs, actions = arrays["observations"].astype(np.float32), arrays["actions"]
    # episodes end at the timeout row 8 (dropped without next_observations) and at the end of the file
    last = 8 if given_next else 7
    np.testing.assert_array_equal(ds.episode_ends, [last + 1, ds.rewards.size])
    assert ds.stats.n_episodes == 2
    np.testing.assert_array_equal(ds.terminals[:last + 1], terminals[:last + 1])  # still the bootstrap mask
    np.testing.assert_array_equal(ds.timeouts[:last + 1], np.arange(last + 1) == last)
    # inside the cluster the trajectory goes on: the real next state and the action taken there
    np.testing.assert_array_equal(ds.next_actions[2:5], actions[3:6])
    if not given_next:
        np.testing.assert_array_equal(ds.next_observations[2:5], obs[3:6])
        assert ds.has_successor.all()


def test_d4rl_antmaze_file_under_d4rls_own_name(write_d4rl, isolated_roots: Path) -> None:
    own = D4RL_URLS["antmaze-medium-play-v2"].rsplit("/", 1)[1]
    write_d4rl(f"d4rl/{own}", **antmaze_arrays())
    assert "antmaze-medium-play-v2" in local_d4rl_names()
    ds = load("antmaze-medium-play-v2")
    assert ds.env_id == "raorl/antmaze-medium-v2" and ds.name == "antmaze-medium-play-v2"
    assert load(isolated_roots / "d4rl" / own).spec.level == "medium-play"


def test_d4rl_antmaze_goal_is_required_and_checked(write_d4rl, raises) -> None:
    path = write_d4rl("antmaze-umaze-v2.hdf5", **sized(29, 8))
    with raises(path, "infos/goal", "missing"):
        load(path)
    path = write_d4rl("antmaze-umaze-diverse-v2.hdf5", **{**antmaze_arrays(), "infos/goal": np.zeros((12, 3))})
    with raises(path, "infos/goal", r"shape \(12, 3\), expected \(12, 2\)"):
        load(path)


def test_d4rl_antmaze_observation_size(write_d4rl, raises) -> None:
    path = write_d4rl("antmaze-large-play-v2.hdf5", **{**antmaze_arrays(), "observations": np.zeros((12, 27))})
    with raises(path, "observations", "raorl/antmaze-large-v2"):
        load(path)


@SMALL
@given(rows=st.integers(0, 20).filter(lambda n: n != ROWS), row=st.integers(0, ROWS - 1),
       bad=st.sampled_from([np.nan, np.inf]))
def test_bad_goals_never_load(write_d4rl, rows: int, row: int, bad: float, raises) -> None:
    path = write_d4rl("antmaze-umaze-v2.hdf5", **antmaze_arrays(n_goal_rows=rows))
    with raises(path, "infos/goal", f"has {rows} rows"):
        load(path)
    arrays = antmaze_arrays()
    arrays["infos/goal"][row, 1] = bad
    path = write_d4rl("antmaze-umaze-v2.hdf5", **arrays)
    with raises(path, "infos/goal", f"NaN or inf at row {row}"):
        load(path)


def test_d4rl_adroit_file(write_d4rl, raises) -> None:
    ds = load(write_d4rl("pen-cloned-v1.hdf5", **sized(45, 24)))
    assert ds.env_id == "raorl/pen-v1" and (ds.ref_min_score, ds.ref_max_score) == (96.262799, 3076.8331017826877)
    path = write_d4rl("door-expert-v1.hdf5", **sized(45, 24))
    with raises(path, "observations", "raorl/door-v1"):
        load(path)


# ------------------------------------------------------------------------------------ Minari layout


def collect(root: Path, dataset_id: str, env: gym.Env, episodes: int, eval_env: gym.Env | None = None) -> Path:
    import minari

    with pytest.MonkeyPatch.context() as mp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mp.setenv("MINARI_DATASETS_PATH", str(root))
        collector = minari.DataCollector(env)
        collector.action_space.seed(0)
        for seed in range(episodes):
            collector.reset(seed=seed)
            while True:
                _, _, terminated, truncated, _ = collector.step(collector.action_space.sample())
                if terminated or truncated:
                    break
        collector.create_dataset(dataset_id=dataset_id, algorithm_name="random", eval_env=eval_env)
        collector.close()
    return root / dataset_id


@pytest.fixture(scope="module")
def minari_templates(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Gymnasium-Robotics' AntMaze (dictionary observations, as Minari's D4RL/antmaze) and pen, random actions."""
    gym.register_envs(gymnasium_robotics)
    root = tmp_path_factory.mktemp("minari_templates")
    eval_map = [[1, 1, 1, 1, 1], [1, "r", 0, 0, 1], [1, 1, 1, 0, 1], [1, "g", 0, 0, 1], [1, 1, 1, 1, 1]]
    ant = gym.make("AntMaze_UMaze-v4", continuing_task=True, reset_target=False, max_episode_steps=40)
    collect(root, ANTMAZE_ID, ant, episodes=3, eval_env=gym.make("AntMaze_UMaze-v4", maze_map=eval_map))
    collect(root, PEN_ID, gym.make("AdroitHandPen-v1", max_episode_steps=15), episodes=2)
    return root


@pytest.fixture
def minari_copy(minari_templates: Path, isolated_roots: Path):
    def copy(dataset_id: str) -> Path:
        target = isolated_roots / "minari" / dataset_id
        shutil.copytree(minari_templates / dataset_id, target)
        return target

    return copy


def test_minari_antmaze_is_flattened_and_relabelled(minari_copy) -> None:
    folder = minari_copy(ANTMAZE_ID)
    ds = load(ANTMAZE_ID)
    assert ds.env_id == "raorl/antmaze-umaze-gymnasium-v2" and ds.observations.shape == (120, 29)
    with h5py.File(folder / "data" / "main_data.hdf5", "r") as f:
        obs = f["episode_0/observations"]
        flat = np.concatenate([obs["achieved_goal"][:], obs["observation"][:]], axis=1).astype(np.float32)
    np.testing.assert_array_equal(ds.observations[:40], flat[:-1])
    np.testing.assert_array_equal(ds.next_observations[39], flat[-1])
    hit = np.linalg.norm(ds.next_observations[:, :2] - nominal_goal(GYM_FRAME), axis=1) <= 0.5
    np.testing.assert_array_equal(ds.rewards, hit.astype(np.float32))
    np.testing.assert_array_equal(ds.terminals, hit)


def test_relabel_and_summaries_by_hand() -> None:
    goal = nominal_goal(GYM_FRAME)
    next_obs = np.zeros((4, 29))
    next_obs[:, :2] = [goal + [0.0, 0.49], goal + [0.51, 0.0], GYM_FRAME.centre((1, 1)), GYM_FRAME.centre((1, 3))]
    rewards, terminals = relabel(next_obs, GYM_FRAME)
    np.testing.assert_array_equal(rewards, [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(terminals, [True, False, False, False])
    assert success_rate(rewards, np.array([0, 2])) == 0.5
    assert coverage(next_obs[:, :2], GYM_FRAME) == pytest.approx(3 / 7)  # cells (3, 1), (1, 1), (1, 3) of 7
    # quaternions [qw, qx, qy, qz]: episode 0 (rows 0-1) ends on its feet, episode 1 (rows 2-3) on its back,
    # episode 2 (row 4) tilted 60 degrees (still up); only each episode's last row counts
    next_obs = np.zeros((5, 29))
    next_obs[:, 3:7] = [[0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [np.cos(np.pi / 6), np.sin(np.pi / 6), 0, 0]]
    assert upright_at_end(next_obs, np.array([0, 2, 4])) == pytest.approx(2 / 3)


@pytest.mark.parametrize("name, maze, d4rl", [
    ("raorl/antmaze/large-play-v0", "large", True),
    ("antmaze-medium-diverse-v2", "medium", True),
    ("Ant_maze_u-maze_noisy_multistart_True_multigoal_True_sparse.hdf5", "umaze", True),
    ("D4RL/antmaze/umaze-diverse-v1", "umaze", False),
])
def test_frame_of_an_antmaze_dataset_is_its_evaluation_frame(name: str, maze: str, d4rl: bool) -> None:
    spec = parse_spec(name)
    frame = frame_of(spec)
    assert frame is not None and frame.maze.name == maze and frame.d4rl is d4rl
    assert spec.env_id == ("raorl/antmaze-%s-v2" if d4rl else "raorl/antmaze-%s-gymnasium-v2") % maze
    assert frame_of(parse_spec("raorl/hopper/medium-v0")) is None and frame_of(parse_spec("antmaze.hdf5")) is None


def test_minari_antmaze_with_another_evaluation_maze_is_refused(minari_copy, raises) -> None:
    folder = minari_copy(ANTMAZE_ID)
    meta = folder / "data" / "metadata.json"
    metadata = json.loads(meta.read_text())
    spec = json.loads(metadata["eval_env_spec"])
    spec["kwargs"]["maze_map"] = [[1, 1, 1, 1, 1], [1, "g", 0, 0, 1], [1, 1, 1, 0, 1], [1, "r", 0, 0, 1], [1, 1, 1, 1, 1]]
    meta.write_text(json.dumps({**metadata, "eval_env_spec": json.dumps(spec)}))
    with raises(meta, "eval_env_spec", r"starts at \(3, 1\) and ends at \(1, 1\)"):
        load(ANTMAZE_ID)


def test_minari_antmaze_with_an_unreadable_evaluation_spec_is_refused(minari_copy, raises) -> None:
    meta = minari_copy(ANTMAZE_ID) / "data" / "metadata.json"
    meta.write_text(json.dumps({**json.loads(meta.read_text()), "eval_env_spec": "{not json"}))
    with raises(meta, "eval_env_spec", "not a serialised Gymnasium EnvSpec"):
        load(ANTMAZE_ID)


def test_minari_antmaze_and_adroit_are_normalised_with_d4rls_references(minari_copy) -> None:
    # Minari's own references were measured in Gymnasium-Robotics' tasks, not the D4RL tasks these are evaluated in
    for dataset_id, d4rl_ref in ((ANTMAZE_ID, (0.0, 1.0)), (PEN_ID, (96.262799, 3076.8331017826877))):
        meta = minari_copy(dataset_id) / "data" / "metadata.json"
        meta.write_text(json.dumps({**json.loads(meta.read_text()), "ref_min_score": -5.0, "ref_max_score": 452.0}))
        ds = load(dataset_id)
        assert (ds.ref_min_score, ds.ref_max_score) == d4rl_ref


def test_minari_antmaze_layout_errors(minari_copy, raises) -> None:
    folder = minari_copy(ANTMAZE_ID)
    main, meta = folder / "data" / "main_data.hdf5", folder / "data" / "metadata.json"
    metadata = json.loads(meta.read_text())
    space = json.loads(metadata["observation_space"])
    del space["subspaces"]["achieved_goal"]
    meta.write_text(json.dumps({**metadata, "observation_space": json.dumps(space)}))
    with raises(meta, "observation_space", "achieved_goal"):
        load(ANTMAZE_ID)
    meta.write_text(json.dumps(metadata))
    with h5py.File(main, "a") as f:
        del f["episode_1/observations/achieved_goal"]
    with raises(main, "episode_1/observations/achieved_goal", "missing"):
        load(ANTMAZE_ID)
    with h5py.File(main, "a") as f:
        f.create_dataset("episode_1/observations/achieved_goal", data=np.zeros((41, 3)))
    with raises(main, "episode_1/observations/achieved_goal", r"shape \(41, 3\), expected \(T \+ 1, 2\)"):
        load(ANTMAZE_ID)
    with h5py.File(main, "a") as f:
        del f["episode_1/observations/achieved_goal"]
        f.create_dataset("episode_1/observations/achieved_goal", data=np.zeros((40, 2)))
    with raises(main, "episode_1/observations/achieved_goal", "has 40 rows but 'observation' has 41"):
        load(ANTMAZE_ID)


@SMALL
@given(data=st.data())
def test_truncated_minari_antmaze_never_loads(data: st.DataObject, minari_templates: Path, isolated_roots: Path) -> None:
    target = isolated_roots / "minari" / ANTMAZE_ID
    shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(minari_templates / ANTMAZE_ID, target)
    main = target / "data" / "main_data.hdf5"
    blob = main.read_bytes()
    main.write_bytes(blob[: data.draw(st.integers(0, len(blob) - 1), label="cut")])
    with pytest.raises(DatasetError, match=f"^{re.escape(str(main))}: "):
        load(ANTMAZE_ID)


def test_minari_adroit_is_evaluated_in_d4rls_task(minari_copy) -> None:
    minari_copy(PEN_ID)
    ds = load(PEN_ID)
    assert ds.env_id == "raorl/pen-v1" and ds.observations.shape == (30, 45)
    assert (ds.ref_min_score, ds.ref_max_score) == (96.262799, 3076.8331017826877)


def test_data_info_shows_success_and_coverage(minari_copy, capsys: pytest.CaptureFixture) -> None:
    minari_copy(ANTMAZE_ID)
    minari_copy(PEN_ID)
    assert cli.main(["data", "info", ANTMAZE_ID]) == 0
    out = capsys.readouterr().out.splitlines()
    line = next(ln for ln in out if ln.startswith("success"))
    # a return counts the steps at the goal, so no D4RL-normalised return is shown for AntMaze data
    assert next(ln for ln in out if ln.startswith("normalised")).startswith("normalised    n/a (AntMaze data")
    ds = load(ANTMAZE_ID)
    rate, covered = success_rate(ds.rewards, ds.episode_starts), coverage(ds.observations[:, :2], GYM_FRAME)
    assert line.startswith(f"success       {100 * rate:.1f}% of episodes reach the evaluation goal")
    assert f"visit {100 * covered:.0f}% of the umaze maze's free cells" in line
    stands = upright_at_end(ds.next_observations, ds.episode_starts)
    assert f"upright       {100 * stands:.1f}% of episodes end with the ant on its feet (the others turned it over)" in out
    pen = describe(load(PEN_ID)).splitlines()
    assert not any(ln.startswith("success") for ln in pen)
    assert next(ln for ln in pen if ln.startswith("normalised")).endswith("(reference 96.2628 .. 3076.83)")


def test_minari_antmaze_copied_elsewhere_keeps_its_family_and_conventions(minari_templates: Path,
                                                                          tmp_path: Path) -> None:
    from raorl.train import TrainConfig, algo_config

    folder = tmp_path / "copies" / "my-maze-data"  # a path that names neither AntMaze nor a maze
    shutil.copytree(minari_templates / ANTMAZE_ID, folder)
    ds = load(folder)
    assert ds.name == str(folder) and ds.spec.family == "antmaze" and ds.spec.level == "umaze"
    acfg = algo_config(TrainConfig(dataset=str(folder), algo="rebrac", steps=10), ds.spec)
    assert (acfg.reward_scale, acfg.reward_bias) == (100.0, 0.0)  # CORL's AntMaze rewards x 100
    assert ds.data_level == pytest.approx(100 * success_rate(ds.rewards, ds.episode_starts))


def test_data_level_is_the_success_rate_for_antmaze_and_the_normalised_return_otherwise(minari_copy) -> None:
    minari_copy(ANTMAZE_ID)
    minari_copy(PEN_ID)
    ant, pen = load(ANTMAZE_ID), load(PEN_ID)
    assert ant.data_level == pytest.approx(100 * success_rate(ant.rewards, ant.episode_starts))
    assert pen.data_level == pytest.approx(float(pen.normalized_score(pen.stats.return_mean)))


# ------------------------------------------------------------------ CORL's reward conventions, recorded


@pytest.mark.parametrize(("algo", "scale", "bias"), [("rebrac", 100.0, 0.0), ("iql", 1.0, -1.0), ("td3bc", 1.0, -1.0)])
def test_reward_conventions_from_configs_in_the_run_record(write_d4rl, algo: str, scale: float, bias: float) -> None:
    from raorl.runs.record import run_record
    from raorl.train import TrainConfig, algo_config, prepare_arrays

    path = write_d4rl("antmaze-umaze-v2.hdf5", **antmaze_arrays())
    ds = load(path)
    cfg = TrainConfig(dataset=str(path), algo=algo, steps=10)
    acfg = algo_config(cfg, ds.spec)
    record = run_record(cfg, acfg, ds)
    assert (record["algo"]["reward_scale"], record["algo"]["reward_bias"]) == (scale, bias)
    assert record["env_id"] == "raorl/antmaze-umaze-v2"
    arrays, _, _ = prepare_arrays(ds, acfg)
    np.testing.assert_allclose(arrays["rewards"], ds.rewards * scale + bias)
