"""A run directory is self-contained: config.json and the agent files alone re-evaluate, export and attack it."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from raorl import algos
from raorl.export import NumpyActor, export_run
from raorl.robustness import evaluate_robustness, load_agents
from raorl.runs.evaluate import eval_seed, evaluate_run
from raorl.runs.files import AgentWeights, agent_files, agent_path, as_stored, legacy_actor_path, load_agent, save_agent
from raorl.runs.load import load_checkpoint, load_run
from raorl.runs.upgrade import upgrade_run
from raorl.train import TrainConfig, train

TINY = ("hidden_dims=[32,32]",)


def committed_copy(run_dir: Path, dest: Path) -> Path:
    """What a fresh clone holds of a trial: every file except the git-ignored training state and logs."""
    shutil.copytree(run_dir, dest, ignore=shutil.ignore_patterns("state.msgpack", "tb"))
    assert not (dest / "checkpoint" / "state.msgpack").exists()
    return dest


@pytest.fixture(scope="module")
def trained(hopper_hdf5: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "run"
    train(TrainConfig(dataset=str(hopper_hdf5), out=out, steps=20, eval_every=20, eval_episodes=2, batch_size=32,
                      seeds=2, set=TINY), progress=False)
    return out


def test_reevaluating_committed_files_reproduces_the_logged_scores(trained: Path, tmp_path: Path) -> None:
    clone = committed_copy(trained, tmp_path / "clone")
    rows = [json.loads(line) for line in (clone / "metrics.jsonl").read_text().splitlines()]
    last = [r for r in rows if r["step"] == 20]
    assert eval_seed(0, 20) == 20 and eval_seed(2, 20) == 2_000_026
    res = evaluate_run(clone, episodes=2, seed=eval_seed(0, 20))
    assert res["step"] == 20 and res["seeds"] == [0, 1]
    assert res["score_mean"] == [r["score_mean"] for r in last]


def test_agent_files_are_half_precision_with_critic(trained: Path) -> None:
    w = load_agent(agent_path(trained, 0))
    assert w.dtype == "float16" and w.critic is not None
    # the weights in the file are exactly representable in float16
    kernel = w.actor["params"]["MLP_0"]["Dense_0"]["kernel"]
    np.testing.assert_array_equal(kernel, kernel.astype(np.float16).astype(np.float32))


def test_editing_configs_after_training_changes_nothing(trained: Path, tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    clone = committed_copy(trained, tmp_path / "clone")
    before = load_run(clone)
    # today's configs/ now say other networks and penalties for this dataset: the run must not care
    monkeypatch.setattr(algos, "_family_values", lambda *a: ("edited.yaml", {"hidden_dims": [8], "actor_bc": 9.0}))
    assert algos.get_config("rebrac", "hopper-random-tiny").hidden_dims == (8,)
    after = load_run(clone)
    assert after.acfg == before.acfg and after.acfg.hidden_dims == (32, 32)
    (path,) = export_run(clone, "npz", tmp_path / "export")[:1]
    obs = np.random.default_rng(0).normal(size=(8, 11)).astype(np.float32)
    np.testing.assert_allclose(NumpyActor.load(path)(obs), np.asarray(after.algo.act(after.state(0), obs, after.acfg)),
                               atol=1e-5)


def test_committed_trial_is_attacked_again(trained: Path, tmp_path: Path) -> None:
    clone = committed_copy(trained, tmp_path / "clone")
    agents = load_agents(clone)
    assert [a.seed for a in agents] == [0, 1] and agents[0].q is not None
    records = evaluate_robustness(agents[:1], attack="min_q", eps=[0.05], attack_steps=2, episodes=1, seed=0,
                                  max_episode_steps=20, out_dir=tmp_path / "robust", progress=False)
    assert len(records) == 1 and np.isfinite(records[0].returns).all()


def test_actor_only_run_refuses_the_critic_attack(hopper_hdf5: Path, tmp_path: Path) -> None:
    out = tmp_path / "actor_only"
    train(TrainConfig(dataset=str(hopper_hdf5), out=out, steps=10, eval_every=10, eval_episodes=1, batch_size=32,
                      set=TINY, save_critic=False, weights_dtype="float32"), progress=False)
    w = load_agent(agent_path(out, 0))
    assert w.critic is None and w.dtype == "float32"
    (agent,) = load_agents(out)
    assert agent.q is None
    with pytest.raises(ValueError, match="min_q attack needs the agent's critic"):
        evaluate_robustness([agent], attack="min_q", eps=[0.05], episodes=1, seed=0, max_episode_steps=5,
                            out_dir=tmp_path / "r", progress=False)
    random = evaluate_robustness([agent], attack="random", eps=[0.05], episodes=1, seed=0, max_episode_steps=5,
                                 out_dir=tmp_path / "r2", progress=False)
    assert len(random) == 1


def test_agent_file_round_trip_and_errors(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    actor = {"params": {"Dense_0": {"kernel": rng.normal(size=(3, 4)).astype(np.float32)}}}
    w = AgentWeights(actor=actor, critic=None, obs_mean=np.arange(3, dtype=np.float32),
                     obs_std=np.ones(3, np.float32), dtype="float16")
    path = tmp_path / "agent_seed0.safetensors"
    save_agent(path, w)
    back = load_agent(path)
    np.testing.assert_array_equal(back.actor["params"]["Dense_0"]["kernel"], as_stored(actor, "float16")["params"]["Dense_0"]["kernel"])
    np.testing.assert_array_equal(back.obs_mean, w.obs_mean)
    assert back.critic is None
    # equal weights give equal bytes (sorted header)
    save_agent(tmp_path / "again.safetensors", w)
    assert path.read_bytes() == (tmp_path / "again.safetensors").read_bytes()

    path.write_bytes(b"not a safetensors file")
    with pytest.raises(ValueError, match=str(path)):
        load_agent(path)
    with pytest.raises(FileNotFoundError, match="missing.safetensors"):
        load_agent(tmp_path / "missing.safetensors")


def test_agent_files_lists_both_layouts(tmp_path: Path) -> None:
    for path in (agent_path(tmp_path, 1), legacy_actor_path(tmp_path, 0), agent_path(tmp_path, 0),
                 tmp_path / "agent_seed0.json", tmp_path / "critic_seed0.safetensors"):
        path.touch()
    assert agent_files(tmp_path) == sorted([agent_path(tmp_path, 0), agent_path(tmp_path, 1), legacy_actor_path(tmp_path, 0)])


def test_wrong_network_in_agent_file_is_named(trained: Path, tmp_path: Path) -> None:
    clone = committed_copy(trained, tmp_path / "clone")
    cfg = json.loads((clone / "config.json").read_text())
    cfg["algo"]["hidden_dims"] = [64, 64]
    (clone / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(ValueError, match=r"agent_seed0.safetensors: field actor/.*does not match"):
        load_run(clone)


def test_config_json_has_no_machine_path(trained: Path) -> None:
    cfg = json.loads((trained / "config.json").read_text())
    assert "out" not in cfg["train"] and "resume" not in cfg["train"]
    assert len(cfg["obs_mean"]) == cfg["obs_dim"] == len(cfg["obs_std"])


def old_layout(run_dir: Path, dest: Path, keep_state: bool) -> Path:
    """A copy of ``run_dir`` as raorl wrote runs before agent files: float32 actor files, no obs_mean, a machine path."""
    from raorl.checkpoint import save_params
    from raorl.runs.files import slice_seed

    shutil.copytree(run_dir, dest, ignore=None if keep_state else shutil.ignore_patterns("state.msgpack"))
    states = load_checkpoint(run_dir)[0]
    cfg = json.loads((dest / "config.json").read_text())
    for k, seed in enumerate(range(cfg["train"]["seed"], cfg["train"]["seed"] + cfg["train"]["seeds"])):
        agent_path(dest, seed).unlink()
        save_params(dest / f"actor_seed{seed}.safetensors", slice_seed(states, k).actor)
    del cfg["obs_mean"]
    cfg["train"] |= {"out": "/mnt/old-machine/runs/x", "resume": False}
    (dest / "config.json").write_text(json.dumps(cfg))
    return dest


@pytest.mark.parametrize("keep_state", [False, True])
def test_upgrade_of_an_old_run_reproduces_its_scores(hopper_hdf5: Path, tmp_path: Path, keep_state: bool) -> None:
    from raorl.cli import main

    run = train(TrainConfig(dataset=str(hopper_hdf5), algo="td3bc", out=tmp_path / "new", steps=10, eval_every=10,
                            eval_episodes=2, batch_size=32, set=TINY, weights_dtype="float32"), progress=False).run_dir
    old = old_layout(run, tmp_path / "folder" / "old", keep_state)
    with pytest.raises(ValueError, match="raorl upgrade"):
        load_run(old)
    assert main(["upgrade", str(tmp_path / "folder")]) == 0
    # with the training state: agent files replace the old actor file; without: the old file stays as it is
    assert (old / "actor_seed0.safetensors").exists() is not keep_state
    assert agent_path(old, 0).exists() is keep_state
    cfg = json.loads((old / "config.json").read_text())
    assert "out" not in cfg["train"] and "obs_mean" in cfg and "weights" in cfg["upgraded"]
    # td3bc normalises states: the upgraded transform is the dataset's, so the scores are the logged ones
    logged = json.loads((old / "metrics.jsonl").read_text().splitlines()[-1])["score_mean"]
    assert evaluate_run(old, episodes=2, seed=10)["score_mean"] == [logged]
    assert load_run(old).has_critic is keep_state
    # a second pass finds nothing left to do
    assert main(["upgrade", str(tmp_path / "folder")]) == 0


def test_upgrade_adds_the_data_record_and_leaves_the_rest_alone(trained: Path, tmp_path: Path) -> None:
    from raorl.cli import main

    run = committed_copy(trained, tmp_path / "folder" / "run")
    cfg = json.loads((run / "config.json").read_text())
    data = cfg.pop("data")
    (run / "config.json").write_text(json.dumps(cfg))
    agents = {p.name: p.read_bytes() for p in run.glob("agent_seed*.safetensors")}
    assert main(["upgrade", str(tmp_path / "folder")]) == 0
    upgraded = json.loads((run / "config.json").read_text())
    assert upgraded["data"] == data and upgraded["upgraded"] == {
        "data": "computed from the dataset at upgrade time, whose state std equals the run's obs_std (the training data)"}
    assert {k: v for k, v in upgraded.items() if k not in ("data", "upgraded")} == cfg
    assert {p.name: p.read_bytes() for p in run.glob("agent_seed*.safetensors")} == agents
    before = (run / "config.json").read_bytes()
    assert main(["upgrade", str(tmp_path / "folder")]) == 0  # nothing left to do
    assert (run / "config.json").read_bytes() == before


@pytest.mark.parametrize(("scale", "expected"), [
    (1 / 1.02, "a rebuild whose state std differs from the run's obs_std by up to 2%"),
    (1 / 1.5, "is not the one the run was trained on (its state std differs from config.json's obs_std by up to 50%)"),
])
def test_upgrade_says_when_the_dataset_on_disk_is_a_rebuild(trained: Path, tmp_path: Path, scale: float,
                                                              expected: str) -> None:
    run = committed_copy(trained, tmp_path / "run")
    cfg = json.loads((run / "config.json").read_text())
    del cfg["data"]
    cfg["obs_std"] = [s * scale for s in cfg["obs_std"]]  # as if the data on disk had been rebuilt since
    (run / "config.json").write_text(json.dumps(cfg))
    if scale < 1 / 1.1:
        with pytest.raises(ValueError, match=re.escape(expected)):
            upgrade_run(run)
    else:
        upgrade_run(run)
        assert json.loads((run / "config.json").read_text())["upgraded"]["data"].endswith(expected)


def test_upgrade_of_a_complete_run_changes_nothing_and_loads_no_dataset(trained: Path, tmp_path: Path) -> None:
    run = committed_copy(trained, tmp_path / "run")
    cfg = json.loads((run / "config.json").read_text())
    cfg["dataset"] = str(tmp_path / "gone.hdf5")  # would fail to load if upgrade looked at it
    (run / "config.json").write_text(json.dumps(cfg))
    before = (run / "config.json").read_bytes()
    assert upgrade_run(run) == f"{run}: nothing to upgrade"
    assert (run / "config.json").read_bytes() == before
