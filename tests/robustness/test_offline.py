"""raorl.robustness.offline and ``raorl offline-robustness``: robustness scored on dataset states alone, with
hand-computed values on a linear agent; raorl.stats.rank_agreement (Kendall's tau) by hand."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from raorl import stats
from raorl.robustness.agents import Agent
from raorl.robustness.offline import OFFLINE_FILE, offline_scores, sample_states
from raorl.runs.files import agent_files, load_agent, save_agent

STATES = np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]], np.float32)


def linear_agent(with_critic: bool = True) -> Agent:
    """pi(s) = s and Q(s, a) = sum(a): the min-Q attack moves every dimension down by its full radius."""
    return Agent(name="lin", algo="rebrac", seed=3, act=lambda s: s,
                 q=(lambda s, a: jnp.sum(a, axis=-1)) if with_critic else None, env_id="Hopper-v5", ref_min=0.0,
                 ref_max=1.0, obs_std=np.array([1.0, 2.0], np.float32), run_dir="runs/lin")


def test_scores_of_a_linear_agent_by_hand() -> None:
    zero, tenth = offline_scores(linear_agent(), STATES, (0.0, 0.1), attack_steps=4)
    assert (zero.value_drop, zero.action_change) == (0.0, 0.0)
    # radius (0.1, 0.2): s~ = s - radius, so Q drops by 0.3 at every state; |Q(s, pi(s))| averages (2 + 4 + 6) / 3
    assert tenth.value_drop == pytest.approx(0.3, rel=1e-5)
    assert tenth.value_drop_rel == pytest.approx(0.3 / 4.0, rel=1e-5)
    assert tenth.action_change == pytest.approx(np.hypot(0.1, 0.2), rel=1e-5)
    assert (tenth.seed, tenth.eps, tenth.states, tenth.run_dir) == (3, 0.1, 3, "runs/lin")


def test_bad_input_is_refused_naming_the_run_and_the_field() -> None:
    with pytest.raises(ValueError, match=r"runs/lin: field critic: the offline score needs the run's critic"):
        offline_scores(linear_agent(with_critic=False), STATES, (0.1,))
    with pytest.raises(ValueError, match=r"runs/lin: field obs_dim: the run has 2 but the states are \(3, 3\)"):
        offline_scores(linear_agent(), np.ones((3, 3), np.float32), (0.1,))
    with pytest.raises(ValueError, match="attack radii must be >= 0"):
        offline_scores(linear_agent(), STATES, (-0.1,))


def test_states_are_sampled_without_replacement() -> None:
    obs = np.arange(20, dtype=np.float32).reshape(10, 2)
    picked = sample_states(obs, 4, seed=1)
    assert picked.shape == (4, 2) and len({tuple(r) for r in picked}) == 4
    assert sample_states(obs, 50).shape == (10, 2)  # all of them when the data have fewer


def test_rank_agreement_by_hand() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert stats.rank_agreement(x, x).value == pytest.approx(1.0)
    assert stats.rank_agreement(x, -x).value == pytest.approx(-1.0)
    # one discordant pair of ten: (9 - 1) / 10
    swapped = stats.rank_agreement(x, np.array([1.0, 3.0, 2.0, 4.0, 5.0]), reps=500)
    assert swapped.value == pytest.approx(0.8) and swapped.low <= 0.8 <= swapped.high <= 1.0
    with pytest.raises(ValueError, match="length >= 3"):
        stats.rank_agreement(x[:2], x[:2])


def test_cli_scores_a_trained_run(hopper_hdf5: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from raorl.cli import main
    from raorl.train import TrainConfig, train

    run = train(TrainConfig(dataset=str(hopper_hdf5), out=tmp_path / "run", steps=4, eval_every=4, eval_episodes=1,
                            batch_size=16, seeds=2, set=("hidden_dims=[16,16]",)), progress=False).run_dir
    assert main(["offline-robustness", str(run), "--states", "40", "--eps", "0", "0.05"]) == 0
    rows = [json.loads(line) for line in (run / OFFLINE_FILE).read_text().splitlines()]
    assert [(r["seed"], r["eps"]) for r in rows] == [(0, 0.0), (0, 0.05), (1, 0.0), (1, 0.05)]
    assert all(r["states"] == 40 and r["dataset"] == str(hopper_hdf5) for r in rows)
    assert all(r["value_drop"] == 0.0 for r in rows if r["eps"] == 0.0)
    assert all(r["value_drop"] >= 0.0 and r["action_change"] > 0 for r in rows if r["eps"] > 0)
    assert "seed 1: value drop" in capsys.readouterr().out
    # the same run with its agent files rewritten as save_critic=False writes them (no second training)
    actor_only = tmp_path / "actor"
    shutil.copytree(run, actor_only)
    for path in agent_files(actor_only):
        save_agent(path, dataclasses.replace(load_agent(path), critic=None))
    assert main(["offline-robustness", str(actor_only)]) == 2
    assert f"{actor_only}: field critic" in capsys.readouterr().err
