"""A run directory trained before raorl.runs held the run directory's code still loads, re-evaluates to the
scores it logged, and resumes.

The fixture (tests/fixtures/run_before_runs_package) was made with the code of commit 4717a3e: ``raorl.train.train``
of 2 ReBRAC seeds of a [32, 32] network for 40 updates (evaluated every 20, 2 episodes, batch 32) on the tiny
hopper file tests/conftest.py writes, which it holds beside the run so that a resume finds the data the run
recorded (its config.json names it relative to the fixture's folder). It keeps the training state a committed
run lacks (checkpoint/state.msgpack), and leaves out tb/, LOCK and learning_curve.png.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from raorl.runs.evaluate import eval_seed, evaluate_run
from raorl.runs.load import load_run
from raorl.train import TrainConfig, train

FIXTURE = Path(__file__).parents[1] / "fixtures" / "run_before_runs_package"


@pytest.fixture
def old_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of the fixture, the working directory where its config.json's relative dataset path points."""
    shutil.copytree(FIXTURE, tmp_path / "old")
    monkeypatch.chdir(tmp_path / "old")
    return Path("run")


def logged_rows(run_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]


def test_old_run_loads_and_reevaluates_to_its_logged_scores(old_run: Path) -> None:
    run = load_run(old_run)
    assert run.step == 40 and run.seeds == [0, 1] and run.has_critic
    res = evaluate_run(old_run, episodes=2, seed=eval_seed(0, 40))
    assert res["score_mean"] == [r["score_mean"] for r in logged_rows(old_run) if r["step"] == 40]


def test_old_run_resumes_to_more_steps(old_run: Path) -> None:
    before = logged_rows(old_run)
    res = train(TrainConfig(dataset="hopper-random-tiny.hdf5", out=old_run, steps=60, eval_every=20, eval_episodes=2,
                            batch_size=32, seeds=2, set=("hidden_dims=[32,32]",), resume=True), progress=False)
    assert res.step == 60 and np.all(np.isfinite(res.scores))
    after = logged_rows(old_run)
    assert after[:4] == before and [(r["step"], r["seed"]) for r in after[4:]] == [(60, 0), (60, 1)]
    assert json.loads((old_run / "config.json").read_text())["extended"] == [{"steps_before": 40, "steps": 60}]
    assert load_run(old_run).step == 60
    assert evaluate_run(old_run, episodes=2, seed=eval_seed(0, 60))["score_mean"] == [r["score_mean"] for r in after[4:]]
