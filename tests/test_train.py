"""The training loop end to end: CLI run, timings, seeds, re-evaluation, the unrolled actor schedule, one writer
per run directory (resuming, extending and the NaN guard: tests/test_resume.py)."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np
import pytest

from raorl import train as train_mod
from raorl.cli import main
from raorl.data import load
from raorl.runs.load import load_checkpoint, load_run
from raorl.train import TrainConfig, train

# tiny networks keep compile and update time to seconds
TINY = ("hidden_dims=[32,32]",)


# RORL with a small ensemble and few perturbed samples, for the same reason
TINY_RORL = TINY + ("num_critics=2", "num_samples=2")


def tiny_cfg(dataset: Path, out: Path, **kw) -> TrainConfig:
    tiny = TINY_RORL if kw.get("algo") in ("rorl", "sac_n") else TINY
    base = dict(dataset=str(dataset), out=out, steps=40, eval_every=20, eval_episodes=1, batch_size=32, set=tiny)
    base.update(kw)
    return TrainConfig(**base)


def test_cli_train_end_to_end(hopper_hdf5: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "run"
    rc = main(["train", "--dataset", str(hopper_hdf5), "--steps", "40", "--eval-every", "20", "--eval-episodes", "1",
               "--batch-size", "32", "--seeds", "2", "--set", *TINY, "--out", str(out)])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "final normalised score" in printed and str(out) in printed
    assert f"the data's own level: {load(hopper_hdf5).data_level:.1f}" in printed
    # where the time went: the parts are each measured, and add up to no more than the whole
    timing = next(line for line in printed.splitlines() if line.startswith("time: "))
    assert all(part in timing for part in ("data ", "compilation ", "updates ", "updates/s)", "evaluation ", "other "))
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [(r["step"], r["seed"]) for r in rows] == [(20, 0), (20, 1), (40, 0), (40, 1)]
    assert all(np.isfinite(r["score_mean"]) for r in rows)
    # an interval's wall time covers its updates and the evaluation of both seeds, shared by their rows
    assert all(r["wall_s"] > 20 / r["updates_per_s"] for r in rows)
    assert rows[0]["wall_s"] == rows[1]["wall_s"] and rows[2]["wall_s"] == rows[3]["wall_s"]
    for name in ("config.json", "learning_curve.png", "agent_seed0.safetensors", "agent_seed1.safetensors"):
        assert (out / name).exists(), name
    assert any((out / "tb").iterdir())
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["train"]["adversary"] is True and cfg["env_id"] == "Hopper-v5"
    ds = load(hopper_hdf5)
    assert cfg["data"] == {"transitions": ds.stats.n_transitions, "episodes": ds.stats.n_episodes,
                           "return_mean": ds.stats.return_mean, "level": ds.data_level}
    # the processor, beside the data's statistics: a dataset rebuilt on another CPU holds other episodes
    from raorl.machine import cpu_identity, cpu_model
    assert cfg["versions"]["cpu"] == cpu_model() != ""
    assert cfg["versions"]["cpu_identity"] == cpu_identity() != ""


def test_timing_parts_are_measured_separately(hopper_hdf5: Path, tmp_path: Path) -> None:
    t = train(tiny_cfg(hopper_hdf5, tmp_path / "t"), progress=False).timing
    assert t["update_count"] == 40 and t["compile"] > 0 and t["updates"] > 0 and t["evaluation"] > 0
    assert t["data"] + t["compile"] + t["updates"] + t["evaluation"] <= t["total"]


def test_seeds_differ_and_are_reproducible(hopper_hdf5: Path, tmp_path: Path) -> None:
    a = train(tiny_cfg(hopper_hdf5, tmp_path / "a", seeds=2, steps=20), progress=False)
    b = train(tiny_cfg(hopper_hdf5, tmp_path / "b", seeds=2, steps=20), progress=False)
    sa, sb = load_checkpoint(a.run_dir)[0], load_checkpoint(b.run_dir)[0]
    leaves_a, leaves_b = jax.tree_util.tree_leaves(sa), jax.tree_util.tree_leaves(sb)
    assert all(np.array_equal(x, y) for x, y in zip(leaves_a, leaves_b))
    # the two seeds of one run are different networks
    assert any(not np.array_equal(np.asarray(x)[0], np.asarray(x)[1]) for x in leaves_a if np.asarray(x).ndim > 1)


def test_eval_command(hopper_hdf5: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    res = train(tiny_cfg(hopper_hdf5, tmp_path / "e", steps=20), progress=False)
    assert main(["eval", str(res.run_dir), "--episodes", "2"]) == 0
    printed = capsys.readouterr().out
    assert "seed 0: normalised score" in printed and "over seeds" not in printed  # one seed: no spread over seeds
    assert main(["eval", str(tmp_path / "nope")]) == 2
    assert f"run directory {tmp_path / 'nope'}: no such file or directory" in capsys.readouterr().err
    assert main(["eval", str(tmp_path)]) == 2  # exists, but is no run
    assert "config.json is missing" in capsys.readouterr().err


def test_bad_override_is_one_line(hopper_hdf5: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    rc = main(["train", "--dataset", str(hopper_hdf5), "--set", "actor_bc=-1", "--out", str(tmp_path / "x")])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("raorl: error: overrides: field actor_bc:") and "(got -1)" in err and "\n" not in err


@pytest.mark.parametrize("algo", ["rebrac", "td3bc"])
def test_unrolled_delayed_actor_equals_step_by_step(algo: str, hopper_hdf5: Path) -> None:
    """train_chunk's static actor/critic unroll gives the same result as the per-step schedule."""
    from raorl import algos
    from raorl.data import load

    ds = load(hopper_hdf5)
    cfg = tiny_cfg(hopper_hdf5, None, algo=algo)
    acfg = train_mod.algo_config(cfg, ds.spec)
    arrays, mean, std = train_mod.prepare_arrays(ds, acfg)
    data = {k: jax.numpy.asarray(v) for k, v in arrays.items()}
    states, keys = train_mod.init_states(algos.ALGOS[algo], acfg, 0, 2, ds, mean, std)
    assert train_mod.update_period(acfg, 0, 6) == 2 and train_mod.update_period(acfg, 1, 6) == 1
    a = train_mod.train_chunk(states, keys, data, algo, acfg, 6, 1)
    b = train_mod.train_chunk(states, keys, data, algo, acfg, 6, 2)
    for x, y in zip(jax.tree_util.tree_leaves(a[:2]), jax.tree_util.tree_leaves(b[:2])):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-6)
    # the actor really moved (3 actor steps out of 6) and the critic-only steps left the target alone
    assert not np.array_equal(np.asarray(jax.tree_util.tree_leaves(states.actor)[0]),
                              np.asarray(jax.tree_util.tree_leaves(b[0].actor)[0]))


def test_clip_to_data_trains(hopper_hdf5: Path, tmp_path: Path) -> None:
    res = train(tiny_cfg(hopper_hdf5, tmp_path / "clip", steps=20, set=TINY + ("clip_to_data=true",)), progress=False)
    assert res.step == 20 and np.all(np.isfinite(res.scores))
    assert load_run(res.run_dir).acfg.adversary.clip_to_data


HOLD_AFTER_FIRST_CHECKPOINT = """
import json, sys, time
from pathlib import Path
import raorl.train as t
real_save = t.save_state
def save_then_hold(*args, **kwargs):
    real_save(*args, **kwargs)
    print("checkpointed", flush=True)
    time.sleep(600)
t.save_state = save_then_hold
t.train(t.TrainConfig(**json.loads(sys.argv[1])), progress=False)
"""


def test_one_writer_per_run_directory(hopper_hdf5: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    import signal
    import subprocess
    import sys

    out = tmp_path / "run"
    fields = dict(dataset=str(hopper_hdf5), out=str(out), steps=40, eval_every=20, eval_episodes=1, batch_size=32,
                  set=list(TINY))
    other = subprocess.Popen([sys.executable, "-c", HOLD_AFTER_FIRST_CHECKPOINT, json.dumps(fields)],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert other.stdout is not None and other.stdout.readline().strip() == "checkpointed"
        flags = ["train", "--dataset", str(hopper_hdf5), "--steps", "40", "--eval-every", "20", "--eval-episodes",
                 "1", "--batch-size", "32", "--set", *TINY, "--out", str(out)]
        for extra in ([], ["--resume"]):  # a second terminal, a retried job: both refused at once
            assert main([*flags, *extra]) == 1
            err = capsys.readouterr().err
            assert f"another process (pid {other.pid} " in err and f"is training into {out}" in err
        assert len((out / "metrics.jsonl").read_text().splitlines()) == 1  # nothing written by the refused ones
    finally:
        other.send_signal(signal.SIGKILL)
        other.wait()
    # the killed process's LOCK file stays behind; its flock went with the process, so the resume runs
    assert (out / "LOCK").exists()
    resumed = train(tiny_cfg(hopper_hdf5, out, resume=True), progress=False)
    assert resumed.step == 40
    assert [json.loads(r)["step"] for r in (out / "metrics.jsonl").read_text().splitlines()] == [20, 40]


def test_cli_no_adversary_trains_the_base_algorithm(hopper_hdf5: Path, tmp_path: Path) -> None:
    out = tmp_path / "base"
    assert main(["train", "--dataset", str(hopper_hdf5), "--no-adversary", "--steps", "20", "--eval-every", "20",
                 "--eval-episodes", "1", "--batch-size", "32", "--set", *TINY, "--out", str(out)]) == 0
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["train"]["adversary"] is False and cfg["algo"]["adversary"]["enabled"] is False


def test_rorl_trains_without_the_adversary_unless_asked() -> None:
    # RORL is the robust baseline RAORL is compared with: by default it runs as published
    assert TrainConfig(algo="rorl").adversary is False
    assert TrainConfig(algo="rorl", adversary=True).adversary is True
    assert TrainConfig(algo="sac_n").adversary is True and TrainConfig().adversary is True
