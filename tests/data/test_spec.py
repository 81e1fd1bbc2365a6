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


def test_slug_and_local_env() -> None:
    assert parse("raorl/hopper/medium-v0").slug == "hopper-medium-v0"
    assert parse("raorl/hopper/medium-v0").local_env_id == "Hopper-v5"
    assert parse("/a/b/x y.hdf5").slug == "x_y"
    assert parse("D4RL/pen/human-v2").slug == "D4RL-pen-human-v2"
    assert parse("hopper-medium-v2").local_env_id is None


def test_dataset_carries_its_spec(hopper_hdf5) -> None:
    from raorl.data import load

    ds = load(hopper_hdf5)
    assert isinstance(ds.spec, DatasetSpec) and ds.spec.family == "hopper" and ds.spec.source == "d4rl"
    assert ds.spec is ds.spec  # parsed once
