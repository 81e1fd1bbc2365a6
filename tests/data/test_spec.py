"""raorl.data.spec: one parse of a dataset id or path into source, family and level."""

from __future__ import annotations

import pytest

from raorl.data.spec import DatasetSpec, parse


@pytest.mark.parametrize(
    ("name", "source", "family", "level", "small"),
    [
        ("hopper-medium-v2", "d4rl", "hopper", "medium", False),
        ("hopper-medium-expert-v2", "d4rl", "hopper", "medium-expert", False),
        ("raorl/walker2d/medium-replay-v0", "raorl", "walker2d", "medium-replay", False),
        ("raorl/hopper/medium-small-v0", "raorl", "hopper", "medium", True),
        ("raorl/hopper/medium-replay-small-v0", "raorl", "hopper", "medium-replay", True),
        ("mujoco/halfcheetah/expert-v0", "minari", "halfcheetah", "expert", False),
        ("D4RL/antmaze/umaze-diverse-v1", "minari", "antmaze", "umaze-diverse", False),
        ("antmaze-large-play-v2", "d4rl", "antmaze", "large-play", False),
        ("pen-cloned-v1", "d4rl", "pen", "cloned", False),
        ("/data/expert_runs/hopper_medium_expert.hdf5", "d4rl", "hopper", "medium-expert", False),
        ("my_data.hdf5", "d4rl", None, None, False),
    ],
)
def test_parse(name: str, source: str, family: str | None, level: str | None, small: bool) -> None:
    spec = parse(name)
    assert (spec.source, spec.family, spec.level, spec.small) == (source, family, level, small)
    assert spec.name == name


def test_slug_and_env_id() -> None:
    assert parse("raorl/hopper/medium-v0").slug == "hopper-medium-v0"
    assert parse("raorl/hopper/medium-v0").env_id == "Hopper-v5"
    assert parse("/a/b/x y.hdf5").slug == "x_y"
    assert parse("D4RL/pen/human-v2").slug == "D4RL-pen-human-v2"
    assert parse("hopper-medium-v2").env_id == "Hopper-v5"  # D4RL's files are evaluated on Gymnasium's v5
    assert parse("D4RL/mujoco/hopper/medium-v0").env_id is None  # Minari's MuJoCo files name their task


def test_dataset_carries_its_spec(hopper_hdf5) -> None:
    from raorl.data import load

    ds = load(hopper_hdf5)
    assert isinstance(ds.spec, DatasetSpec) and ds.spec.family == "hopper" and ds.spec.source == "d4rl"
    assert ds.spec is ds.spec  # parsed once


ANTMAZE = ["umaze", "umaze-diverse", "medium-play", "medium-diverse", "large-play", "large-diverse"]
ADROIT = [(task, level) for task in ("pen", "door", "hammer", "relocate") for level in ("human", "cloned", "expert")]


@pytest.mark.parametrize("version", ["v0", "v1", "v2"])
@pytest.mark.parametrize("level", ANTMAZE)
def test_every_d4rl_antmaze_id_gets_d4rls_evaluation(level: str, version: str) -> None:
    spec = parse(f"antmaze-{level}-{version}")
    maze = level.split("-")[0]
    assert (spec.source, spec.family, spec.level) == ("d4rl", "antmaze", level)
    assert spec.env_id == f"raorl/antmaze-{maze}-v2"  # D4RL's frame; v0 and v1 ids get the v2 evaluation
    minari = parse(f"D4RL/antmaze/{level}-v1")
    assert (minari.source, minari.level, minari.env_id) == ("minari", level, f"raorl/antmaze-{maze}-gymnasium-v2")
    local = parse(f"raorl/antmaze/{level}-small-v0")
    assert (local.source, local.level, local.small, local.env_id) == ("raorl", level, True, f"raorl/antmaze-{maze}-v2")


@pytest.mark.parametrize(("task", "level"), ADROIT)
def test_every_d4rl_adroit_id_gets_the_v1_hand_task(task: str, level: str) -> None:
    for name, source in ((f"{task}-{level}-v1", "d4rl"), (f"{task}-{level}-v0", "d4rl"), (f"D4RL/{task}/{level}-v2", "minari")):
        spec = parse(name)
        assert (spec.source, spec.family, spec.level, spec.env_id) == (source, task, level, f"raorl/{task}-v1")


def test_d4rls_own_antmaze_file_names_and_other_names() -> None:
    spec = parse("/data/Ant_maze_hardest-maze_noisy_multistart_True_multigoal_True_sparse_fixed.hdf5")
    assert (spec.family, spec.level, spec.env_id) == ("antmaze", "large-diverse", "raorl/antmaze-large-v2")
    assert parse("mujoco/hopper/medium-v0").env_id is None  # Minari's MuJoCo files name their task
    assert parse("antmaze-v2").env_id is None  # no maze named
    assert parse("raorl/antmaze/umaze-v1").source == "minari"  # only -v0 ids are buildable
    assert parse("raorl/antmaze/huge-play-v0").family == "antmaze" and parse("raorl/antmaze/huge-play-v0").source == "minari"


def test_reference_scores_are_d4rls() -> None:
    from raorl.data.registry import REF_SCORES

    # d4rl/infos.py REF_MIN_SCORE / REF_MAX_SCORE (Adroit: the -human-v0 values every v1 id copies)
    assert REF_SCORES["antmaze"] == (0.0, 1.0)
    assert REF_SCORES["pen"] == (96.262799, 3076.8331017826877)
    assert REF_SCORES["hammer"] == (-274.856578, 12794.134825156867)
    assert REF_SCORES["door"] == (-56.512833, 2880.5693087298737)
    assert REF_SCORES["relocate"] == (-6.425911, 4233.877797728884)
