"""raorl.data.build: tiny datasets rolled out from the committed step-0 actors, written into tmp_path.

Every build uses a ``steps`` override of a few hundred to a few thousand steps and a synthetic
behaviour manifest in tmp_path (copies of the committed actor file), never the live manifest.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import h5py
import minari
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from raorl.checkpoint import file_sha256
from raorl.data import load
from raorl.data.behaviour import default_asset_dir
from raorl.data.build import (
    Checkpoint,
    build_dataset,
    format_dataset_list,
    is_local_id,
    list_datasets,
    load_manifest,
    local_ids,
    plan_segments,
    select_policies,
    write_datasets_doc,
)
from raorl.data.registry import LOCAL_TASKS, REF_SCORES
from raorl.machine import cpu_identity, cpu_model

RANDOM_ID = "raorl/hopper/random-v0"
STEPS = 1500


def write_assets(folder: Path, returns: dict[int, float], family: str = "hopper", interval: int = 20_000) -> Path:
    """A behaviour folder: one copy of the committed step-0 actor per step, and a manifest listing them."""
    folder.mkdir(parents=True, exist_ok=True)
    env = gym.make(LOCAL_TASKS[family])
    checkpoints = []
    for step, ret in returns.items():
        name = f"actor_{step:07d}.safetensors"
        shutil.copy(default_asset_dir(family) / "actor_0000000.safetensors", folder / name)
        checkpoints.append({"step": step, "file": name, "sha256": file_sha256(folder / name), "return_mean": ret})
    manifest = {
        "task": family, "env_id": LOCAL_TASKS[family], "obs_dim": env.observation_space.shape[0],
        "act_dim": env.action_space.shape[0],
        "config": {"hidden_dims": [256, 256], "checkpoint_every": interval, "total_steps": 1_000_000},
        "checkpoints": checkpoints,
    }
    (folder / "manifest.json").write_text(json.dumps(manifest))
    return folder


def episodes(root: Path, dataset_id: str, monkeypatch: pytest.MonkeyPatch) -> list[minari.EpisodeData]:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return list(minari.load_dataset(dataset_id).iterate_episodes())


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Minari roots holding hopper random (1500 steps): two built with seed 0, one with seed 1."""
    assets = write_assets(tmp_path_factory.mktemp("assets"), {0: 16.0})
    roots = {}
    for name, seed in (("a", 0), ("b", 0), ("other", 1)):
        roots[name] = tmp_path_factory.mktemp(f"root_{name}")
        build_dataset(RANDOM_ID, seed=seed, root=roots[name], progress=False, steps=STEPS, asset_dir=assets)
    return roots


def test_ids() -> None:
    ids = local_ids()
    assert len(ids) == len(set(ids)) == 30
    assert {"raorl/hopper/medium-small-v0", "raorl/walker2d/medium-replay-v0"} <= set(ids)
    assert all(is_local_id(i) for i in ids)
    assert not any(is_local_id(i) for i in ("raorl/ant/medium-v0", "raorl/hopper/medium-v1", "hopper-medium-v2"))
    with pytest.raises(ValueError) as refused:
        build_dataset("raorl/hopper/best-v0")
    message = str(refused.value)
    assert message.startswith("unknown dataset id 'raorl/hopper/best-v0'; locally buildable ids: raorl/<hopper|")
    assert "|medium-replay|" in message and "raorl/antmaze/<umaze|umaze-diverse|" in message and "[-small]-v0" in message


def test_selection_rule_on_a_synthetic_manifest(tmp_path: Path) -> None:
    returns = {0: 10.0, 20_000: 300.0, 40_000: 1200.0, 60_000: 3000.0, 80_000: 2900.0}
    manifest = load_manifest("hopper", write_assets(tmp_path, returns))
    medium, expert = select_policies(manifest.checkpoints)
    assert (medium.step, expert.step) == (40_000, 60_000)  # |1200 - 1000| < |300 - 1000|


@given(st.lists(st.floats(-500, 5000, allow_nan=False), min_size=1, max_size=12))
def test_selection_rule_property(returns: list[float]) -> None:
    checkpoints = [Checkpoint(20_000 * k, f"{k}", "", r) for k, r in enumerate(returns)]
    medium, expert = select_policies(checkpoints)
    assert expert.return_mean == max(returns)
    assert expert.step == 20_000 * returns.index(max(returns))  # ties: the earliest
    gaps = [abs(r - max(returns) / 3) for r in returns]
    assert abs(medium.return_mean - expert.return_mean / 3) == min(gaps)
    assert medium.step == 20_000 * gaps.index(min(gaps))


def test_segments_follow_the_recipe(tmp_path: Path) -> None:
    # medium = 60k (closest to 3000 / 3); training spent 40k steps at the 20k checkpoint
    manifest = load_manifest("hopper", write_assets(tmp_path, {0: 10.0, 20_000: 200.0, 60_000: 900.0, 80_000: 3000.0}))
    plan = {level: plan_segments(level, manifest) for level in ("random", "medium", "expert", "medium-replay", "medium-expert")}
    assert [(s.checkpoint.step, s.steps) for s in plan["random"]] == [(0, 1_000_000)]
    assert [(s.checkpoint.step, s.steps) for s in plan["medium"]] == [(60_000, 1_000_000)]
    assert [(s.checkpoint.step, s.steps) for s in plan["expert"]] == [(80_000, 1_000_000)]
    assert [(s.checkpoint.step, s.steps) for s in plan["medium-replay"]] == [(0, 20_000), (20_000, 40_000), (60_000, 20_000)]
    assert plan["medium-expert"] == plan["medium"] + plan["expert"]  # same labels: the same episodes
    small = plan_segments("medium-replay", manifest, small=True)
    assert [s.steps for s in small] == [2_000, 4_000, 2_000]
    assert [s.steps for s in plan_segments("medium", manifest, small=True)] == [100_000]
    assert [s.steps for s in plan_segments("medium-replay", manifest, steps=7)] == [7, 7, 7]
    with pytest.raises(ValueError, match="steps must be positive"):
        plan_segments("medium", manifest, steps=0)


def test_same_seed_same_bytes_other_seed_other_data(built: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    def arrays(root: Path) -> dict[str, np.ndarray]:
        eps = episodes(root, RANDOM_ID, monkeypatch)
        return {k: np.concatenate([getattr(e, k) for e in eps])
                for k in ("observations", "actions", "rewards", "terminations", "truncations")}

    a, b, other = arrays(built["a"]), arrays(built["b"]), arrays(built["other"])
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].tobytes() == b[key].tobytes(), key
    assert not np.array_equal(a["actions"][:100], other["actions"][:100])
    assert not np.array_equal(a["observations"][:1], other["observations"][:1])  # reset seeds differ too


def test_built_dataset_has_the_statistics_it_should(built: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    eps = episodes(built["a"], RANDOM_ID, monkeypatch)
    dataset = minari.load_dataset(RANDOM_ID)
    assert dataset.total_steps == STEPS == sum(len(e.rewards) for e in eps)
    for e in eps:
        n = len(e.rewards)
        assert 0 < n <= 1000 and e.observations.shape == (n + 1, 11) and e.actions.shape == (n, 3)
        assert not e.terminations[:-1].any() and not e.truncations[:-1].any()  # flags only at the end
        assert e.terminations[-1] or e.truncations[-1]
        assert np.all(np.abs(e.actions) <= 1.0)
    # the random hopper falls: every episode terminates, except the last, cut by the step budget
    assert all(e.terminations[-1] and not e.truncations[-1] for e in eps[:-1])
    assert eps[-1].truncations[-1] and not eps[-1].terminations[-1]
    # each episode starts from the reset of its recorded seed
    first = dataset.storage.get_episode_metadata([1])
    seed = next(iter(first))["seed"]
    np.testing.assert_allclose(eps[1].observations[0], gym.make("Hopper-v5").reset(seed=int(seed))[0], rtol=1e-6)

    meta = dataset.storage.metadata
    returns = np.array([e.rewards.astype(np.float64).sum() for e in eps])
    summary = meta["raorl"]["summary"]
    assert summary["n_episodes"] == len(eps) and summary["n_transitions"] == STEPS
    assert summary["n_terminated"] == len(eps) - 1 and summary["n_truncated"] == 1
    np.testing.assert_allclose([summary["return_mean"], summary["return_min"], summary["return_max"]],
                               [returns.mean(), returns.min(), returns.max()], rtol=1e-9)
    assert (meta["ref_min_score"], meta["ref_max_score"]) == REF_SCORES["hopper"]
    assert meta["algorithm_name"] == "SAC (raorl.data.behaviour)" and dataset.spec.env_spec.id == "Hopper-v5"
    assert meta["raorl"]["seed"] == 0 and meta["raorl"]["segments"][0]["checkpoint_step"] == 0
    assert meta["raorl"]["cpu"] == cpu_model()  # a build's episodes depend on the processor (docs/datasets.md)
    assert meta["raorl"]["cpu_identity"] == cpu_identity()
    assert meta["raorl"]["segments"][0]["sha256"] == file_sha256(default_asset_dir("hopper") / "actor_0000000.safetensors")


def test_raorl_data_load_reads_it(built: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(built["a"]))
    data = load(RANDOM_ID)
    assert len(data.rewards) == STEPS and data.env_id == "Hopper-v5"
    assert data.terminals.sum() == len(data.episode_starts) - 1 and data.timeouts[-1] == 1.0
    assert (data.ref_min_score, data.ref_max_score) == REF_SCORES["hopper"]


def test_episodes_do_not_depend_on_what_runs_beside_them(built: dict[str, Path], tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    # 700 steps run on 1 environment, 1500 on 2: the shorter dataset is a prefix of the longer
    build_dataset(RANDOM_ID, root=tmp_path, progress=False, steps=700, asset_dir=write_assets(tmp_path / "a", {0: 1.0}))
    short, long = episodes(tmp_path, RANDOM_ID, monkeypatch), episodes(built["a"], RANDOM_ID, monkeypatch)
    for s, full in zip(short, long):
        n = len(s.rewards)
        np.testing.assert_array_equal(s.actions, full.actions[:n])
        np.testing.assert_array_equal(s.observations, full.observations[: n + 1])
    assert short[-1].truncations[-1]


def test_time_limit_truncates_and_the_budget_cuts(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # HalfCheetah never terminates: two full 1000-step episodes, then 500 steps cut by the budget
    assets = write_assets(tmp_path / "assets", {0: 1.0}, family="halfcheetah")
    build_dataset("raorl/halfcheetah/random-v0", root=tmp_path, progress=False, steps=2500, asset_dir=assets)
    eps = episodes(tmp_path, "raorl/halfcheetah/random-v0", monkeypatch)
    assert [len(e.rewards) for e in eps] == [1000, 1000, 500]
    assert all(e.truncations[-1] and not e.terminations.any() for e in eps)


def test_mixtures_are_made_of_their_parts(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture) -> None:
    # expert = 40k (1200); medium = 20k (400 = 1200 / 3); all three actors share the step-0 weights
    assets = write_assets(tmp_path / "assets", {0: 10.0, 20_000: 400.0, 40_000: 1200.0})
    ids = {level: f"raorl/hopper/{level}-small-v0" for level in ("medium", "expert", "medium-expert", "medium-replay")}
    for dataset_id in ids.values():
        build_dataset(dataset_id, root=tmp_path, progress=False, steps=300, asset_dir=assets)
    printed = capsys.readouterr().out
    assert all(f"{level} episodes taken from the built {ids[level]}" in printed for level in ("medium", "expert"))
    got = {level: episodes(tmp_path, i, monkeypatch) for level, i in ids.items()}
    assert len(got["medium-expert"]) == len(got["medium"]) + len(got["expert"])
    for mixed, part in zip(got["medium-expert"], got["medium"] + got["expert"]):
        np.testing.assert_array_equal(mixed.observations, part.observations)
        np.testing.assert_array_equal(mixed.actions, part.actions)
    # medium-replay rolls out steps 0 and 20k (each for the 300-step override), in that order
    segments = minari.load_dataset(ids["medium-replay"]).storage.metadata["raorl"]["segments"]
    assert [(s["checkpoint_step"], s["steps"]) for s in segments] == [(0, 300), (20_000, 300)]
    assert sum(len(e.rewards) for e in got["medium-replay"]) == 600
    # a different stream per checkpoint, although the weights are equal
    assert not np.array_equal(got["medium"][0].actions[:5], got["expert"][0].actions[:5])
    # medium-expert above was read back from the built medium and expert; rolled out afresh (no
    # parts in this root) it is the same file content, seeds and flags included
    fresh = tmp_path / "fresh"
    build_dataset(ids["medium-expert"], root=fresh, progress=False, steps=300, asset_dir=assets)
    assert _hdf5_content(fresh / ids["medium-expert"]) == _hdf5_content(tmp_path / ids["medium-expert"])
    # a part built with another seed is not reused
    other = tmp_path / "other"
    build_dataset(ids["medium"], root=other, seed=1, progress=False, steps=300, asset_dir=assets)
    build_dataset(ids["medium-expert"], root=other, progress=False, steps=300, asset_dir=assets)
    printed = capsys.readouterr().out
    assert "medium episodes taken" not in printed and "expert episodes taken" not in printed
    assert _hdf5_content(other / ids["medium-expert"]) == _hdf5_content(fresh / ids["medium-expert"])


def _hdf5_content(dataset_dir: Path) -> list[tuple[str, int, bytes]]:
    with h5py.File(dataset_dir / "data" / "main_data.hdf5") as f:
        return [(f"{g}/{k}", int(f[g].attrs["seed"]), f[g][k][()].tobytes()) for g in sorted(f) for k in sorted(f[g])]


def test_bad_inputs_raise_clear_errors(built: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="raorl behaviour train walker2d"):
        build_dataset("raorl/walker2d/medium-v0", root=tmp_path, asset_dir=tmp_path / "nothing")
    assets = write_assets(tmp_path / "assets", {0: 1.0})
    with pytest.raises(FileExistsError, match="overwrite"):
        build_dataset(RANDOM_ID, root=built["a"], asset_dir=assets)

    manifest = json.loads((assets / "manifest.json").read_text())
    manifest["checkpoints"][0]["sha256"] = "0" * 64
    (assets / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"actor_0000000\.safetensors: sha256 .* does not match field sha256"):
        build_dataset(RANDOM_ID, root=tmp_path, asset_dir=assets, steps=10)

    del manifest["checkpoints"][0]["return_mean"]
    (assets / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"manifest\.json: field checkpoints\[0\]\.return_mean: required"):
        load_manifest("hopper", assets)
    manifest["checkpoints"][0]["return_mean"], manifest["config"]["checkpoint_every"] = 1.0, 0
    (assets / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match=r"manifest\.json: field config\.checkpoint_every: .* than or equal to 1 \(got 0\)"):
        load_manifest("hopper", assets)
    (assets / "manifest.json").write_text("{")
    with pytest.raises(ValueError, match="manifest.json: not valid JSON"):
        load_manifest("hopper", assets)

    write_assets(assets, {0: 1.0})
    (assets / "actor_0000000.safetensors").unlink()
    with pytest.raises(FileNotFoundError, match="actor_0000000.safetensors is missing"):
        build_dataset(RANDOM_ID, root=tmp_path, asset_dir=assets, steps=10)
    assert not (tmp_path / RANDOM_ID).exists()

    late = load_manifest("hopper", write_assets(tmp_path / "late", {20_000: 5.0}))
    with pytest.raises(ValueError, match="no step-0"):
        plan_segments("random", late)


def test_list_datasets(built: dict[str, Path], isolated_roots: Path, minari_dataset: Path) -> None:
    root = isolated_roots / "minari"
    shutil.copytree(built["a"] / RANDOM_ID, root / RANDOM_ID)
    with h5py.File(isolated_roots / "d4rl" / "hopper_medium_replay-v2.hdf5", "w") as f:
        f.create_dataset("rewards", data=np.zeros(7, np.float32))
    entries = {e.dataset_id: e for e in list_datasets()}
    assert set(local_ids()) <= set(entries)
    built_entry = entries[RANDOM_ID]
    assert built_entry.present and built_entry.n_transitions == STEPS and built_entry.location == str(root / RANDOM_ID)
    assert not entries["raorl/hopper/medium-v0"].present
    assert "raorl data build raorl/hopper/medium-v0" in entries["raorl/hopper/medium-v0"].location
    assert entries["raorl/hopper/unit-v0"].source == "minari" and entries["raorl/hopper/unit-v0"].present
    d4rl = entries["hopper-medium-replay-v2"]
    assert d4rl.source == "d4rl" and d4rl.present and d4rl.n_transitions == 7
    table = format_dataset_list(list(entries.values())).splitlines()
    assert table[0].split() == ["id", "source", "present", "transitions", "episodes", "location"]
    assert len(table) == len(entries) + 1
    assert any(line.startswith(RANDOM_ID) and " yes " in line and "1,500" in line for line in table)


def test_datasets_doc(built: dict[str, Path], tmp_path: Path) -> None:
    path = write_datasets_doc(tmp_path / "docs" / "datasets.md", root=built["a"])
    text = path.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| `raorl/") and "/antmaze/" not in line
            and "/pen/" not in line]
    assert len(rows) == 15
    ours = next(r for r in rows if r.startswith(f"| `{RANDOM_ID}`")).split(" | ")
    summary = json.loads((built["a"] / RANDOM_ID / "data" / "metadata.json").read_text())["raorl"]["summary"]
    assert ours[1:3] == ["1,500", f"{summary['n_episodes']:,}"]
    assert ours[3] == f"{summary['return_mean']:,.1f}" and ours[6] == f"{summary['normalized_mean']:,.1f}"
    assert ours[7:10] == ["1,000,000", "45,240", "n/a"]  # D4RL's hopper-random-v2 figures
    assert ours[10].startswith("0: 1,500")
    assert "| `raorl/walker2d/medium-replay-v0` | not built |" in text and "| n/a | 1,093 |" in text
    assert "TFDS" in text and "v5" in text and "our own SAC" in text
    assert "- hopper (random): seed 0, checkpoints up to step 0 (SAC training not finished" in text
    small = write_datasets_doc(tmp_path / "small.md", small=True, root=built["a"]).read_text()
    assert small.count("not built") == 15 + 6 + 2 and "raorl/hopper/medium-small-v0" in small


def test_load_notes_a_dataset_older_than_the_shipped_checkpoints(built: dict[str, Path], monkeypatch: pytest.MonkeyPatch,
                                                                  capsys: pytest.CaptureFixture) -> None:
    import dataclasses

    import raorl.data.build as build_mod
    from raorl.data import load

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(built["a"]))
    meta = json.loads((built["a"] / RANDOM_ID / "data" / "metadata.json").read_text())["raorl"]
    real = build_mod.load_manifest("hopper", asset_dir=Path(meta["manifest"]).parent)
    newer = dataclasses.replace(real, checkpoints=[*real.checkpoints,
                                                   dataclasses.replace(real.checkpoints[-1], step=10**7)])
    monkeypatch.setattr(build_mod, "load_manifest", lambda family, asset_dir=None: newer)
    load(RANDOM_ID)
    assert "rebuild with `raorl data build" in capsys.readouterr().err
    monkeypatch.setattr(build_mod, "load_manifest", lambda family, asset_dir=None: real)
    load(RANDOM_ID)
    assert "rebuild" not in capsys.readouterr().err
