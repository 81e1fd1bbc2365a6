"""Stopped runs: a killed run resumes to the bits of an uninterrupted one, a finished run extends to the longer
run, a changed config or dataset is refused on resume, and the NaN guard keeps the last good checkpoint."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np
import pytest

from raorl import train as train_mod
from raorl.cli import main
from raorl.runs.load import load_checkpoint
from raorl.train import TrainConfig, TrainingDiverged, train
from tests.test_train import tiny_cfg


def kill_after_first_checkpoint(cfg: TrainConfig, monkeypatch: pytest.MonkeyPatch) -> None:
    """Train ``cfg`` and stop it right after its first checkpoint, as a Ctrl-C or an OOM kill would."""
    real_save = train_mod.save_state

    def save_then_die(*args, **kwargs):
        real_save(*args, **kwargs)
        raise KeyboardInterrupt

    with monkeypatch.context() as mp:
        mp.setattr(train_mod, "save_state", save_then_die)
        with pytest.raises(KeyboardInterrupt):
            train(cfg, progress=False)


@pytest.mark.parametrize("algo", ["rebrac", "td3bc", "iql", "rorl"])
def test_resume_equals_uninterrupted(algo: str, hopper_hdf5: Path, tmp_path: Path,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    full = train(tiny_cfg(hopper_hdf5, tmp_path / "full", algo=algo), progress=False)

    kill_after_first_checkpoint(tiny_cfg(hopper_hdf5, tmp_path / "cut", algo=algo), monkeypatch)
    assert load_checkpoint(tmp_path / "cut")[2] == 20

    resumed = train(tiny_cfg(hopper_hdf5, tmp_path / "cut", algo=algo, resume=True), progress=False)
    assert resumed.step == 40
    s_full, s_res = load_checkpoint(full.run_dir)[0], load_checkpoint(resumed.run_dir)[0]
    for x, y in zip(jax.tree_util.tree_leaves(s_full), jax.tree_util.tree_leaves(s_res)):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    assert drop_timings(full.run_dir / "metrics.jsonl") == drop_timings(resumed.run_dir / "metrics.jsonl")


def test_resume_rejects_changed_config(hopper_hdf5: Path, tmp_path: Path) -> None:
    train(tiny_cfg(hopper_hdf5, tmp_path / "r", steps=20), progress=False)
    with pytest.raises(ValueError, match="batch_size"):
        train(tiny_cfg(hopper_hdf5, tmp_path / "r", steps=20, batch_size=64, resume=True), progress=False)
    with pytest.raises(FileExistsError):
        train(tiny_cfg(hopper_hdf5, tmp_path / "r"), progress=False)
    with pytest.raises(ValueError, match=r"steps differs from the saved run \(20\) \(a run can be extended"):
        train(tiny_cfg(hopper_hdf5, tmp_path / "r", steps=10, resume=True), progress=False)


def drop_timings(path: Path) -> list[dict]:
    """metrics.jsonl's rows without the timings, which differ between any two runs."""
    return [{k: v for k, v in json.loads(r).items() if k not in ("updates_per_s", "wall_s")}
            for r in path.read_text().splitlines()]


@pytest.mark.parametrize("algo", ["rebrac", "td3bc", "rorl"])
def test_extending_a_finished_run_equals_the_longer_run(algo: str, hopper_hdf5: Path, tmp_path: Path) -> None:
    longer = train(tiny_cfg(hopper_hdf5, tmp_path / "long", algo=algo, steps=80), progress=False)
    train(tiny_cfg(hopper_hdf5, tmp_path / "ext", algo=algo, steps=40), progress=False)
    extended = train(tiny_cfg(hopper_hdf5, tmp_path / "ext", algo=algo, steps=80, resume=True), progress=False)
    assert extended.step == 80
    for x, y in zip(jax.tree_util.tree_leaves(load_checkpoint(longer.run_dir)[0]),
                    jax.tree_util.tree_leaves(load_checkpoint(extended.run_dir)[0])):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    assert drop_timings(longer.run_dir / "metrics.jsonl") == drop_timings(extended.run_dir / "metrics.jsonl")
    assert (longer.run_dir / "agent_seed0.safetensors").read_bytes() == \
        (extended.run_dir / "agent_seed0.safetensors").read_bytes()
    record = json.loads((extended.run_dir / "config.json").read_text())
    assert record["extended"] == [{"steps_before": 40, "steps": 80}]
    assert record["train"]["steps"] == record["algo"]["total_steps"] == 80
    # config.json now describes the longer run: it resumes as such
    assert train(tiny_cfg(hopper_hdf5, tmp_path / "ext", algo=algo, steps=80, resume=True), progress=False).step == 80


def test_extending_iql_is_refused_with_the_reason(hopper_hdf5: Path, tmp_path: Path) -> None:
    train(tiny_cfg(hopper_hdf5, tmp_path / "r", algo="iql", steps=20), progress=False)
    with pytest.raises(ValueError, match=r"steps: iql's learning-rate schedule was set for the saved run's 20 updates"
                                         r".*--steps 40 and another --out"):
        train(tiny_cfg(hopper_hdf5, tmp_path / "r", algo="iql", steps=40, resume=True), progress=False)


def test_resume_needs_the_run_directory(hopper_hdf5: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["train", "--dataset", str(hopper_hdf5), "--resume"]) == 2
    assert "--resume: give the run directory to continue with --out" in capsys.readouterr().err


@pytest.mark.parametrize("block, field, value", [("algo", "actor_bc", 0.5), ("data", "transitions", 7)])
def test_resume_refuses_changed_configs_or_data(block: str, field: str, value: float, hopper_hdf5: Path,
                                                tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    kill_after_first_checkpoint(tiny_cfg(hopper_hdf5, tmp_path / "cut"), monkeypatch)
    # as if configs/ (or the dataset) had held another value when the run started
    path = tmp_path / "cut" / "config.json"
    record = json.loads(path.read_text())
    now = record[block][field]
    record[block][field] = value
    path.write_text(json.dumps(record))
    with pytest.raises(ValueError, match=rf"config.json: {block}.{field} was {value} when the run started, now {now}"):
        train(tiny_cfg(hopper_hdf5, tmp_path / "cut", resume=True), progress=False)
    # a field the saved record lacks (added to the configs later) is not a change
    del record[block][field]
    path.write_text(json.dumps(record))
    assert train(tiny_cfg(hopper_hdf5, tmp_path / "cut", resume=True), progress=False).step == 40


def test_resume_after_a_kill_while_a_metrics_row_was_appended(hopper_hdf5: Path, tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    kill_after_first_checkpoint(tiny_cfg(hopper_hdf5, tmp_path / "cut"), monkeypatch)
    metrics = tmp_path / "cut" / "metrics.jsonl"
    kept = metrics.read_text()
    # the next interval's row, cut short by the kill: no newline at the end of the file
    metrics.write_text(kept + '{"step": 40, "se')
    resumed = train(tiny_cfg(hopper_hdf5, tmp_path / "cut", resume=True), progress=False)
    assert resumed.step == 40
    rows = [json.loads(r) for r in metrics.read_text().splitlines()]
    assert [r["step"] for r in rows] == [20, 40] and metrics.read_text().startswith(kept)


def test_fresh_start_replaces_an_interrupted_start_and_refuses_a_finished_run(hopper_hdf5: Path, tmp_path: Path) -> None:
    run = tmp_path / "r"
    run.mkdir()
    # a start killed after its first row was appended but before its checkpoint was written
    (run / "metrics.jsonl").write_text('{"step": 20, "seed": 0, "score_mean": 1.0}\n')
    result = train(tiny_cfg(hopper_hdf5, run, steps=20), progress=False)
    rows = [json.loads(r) for r in (run / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [20] and rows[0]["score_mean"] == result.history[0]["score_mean"]
    # a finished run without its checkpoint (as results are committed) is never trained over
    for f in (run / "checkpoint").iterdir():
        f.unlink()
    before = (run / "agent_seed0.safetensors").read_bytes()
    with pytest.raises(FileExistsError, match="agent_seed0.safetensors: .* already holds trained agents"):
        train(tiny_cfg(hopper_hdf5, run, steps=20), progress=False)
    assert (run / "agent_seed0.safetensors").read_bytes() == before


def test_nan_guard_keeps_last_good_checkpoint(hopper_hdf5: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    real = train_mod.compile_chunk
    calls = {"n": 0}

    def poisoned_compile(*args, **kwargs):
        chunk = real(*args, **kwargs)

        def poisoned(*chunk_args):
            states, keys, metrics = chunk(*chunk_args)
            calls["n"] += 1
            if calls["n"] == 2:
                metrics = {k: v * np.nan for k, v in metrics.items()}
            return states, keys, metrics

        return poisoned

    monkeypatch.setattr(train_mod, "compile_chunk", poisoned_compile)
    out = tmp_path / "nan"
    with pytest.raises(TrainingDiverged, match="non-finite"):
        train(tiny_cfg(hopper_hdf5, out), progress=False)
    assert load_checkpoint(out)[2] == 20
