"""The scripts' own logic: diagnosis measurements and result maintenance (scripts/ is not a package: loaded from its file)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses resolve their annotations through sys.modules
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("gamma", [0.99, 0.5])
def test_forward_distance_discounted_return_and_distance(gamma: float) -> None:
    attack_episodes = _load("attack_episodes")
    env = attack_episodes.ForwardDistance(gym.make("Hopper-v5"), gamma)
    reference = gym.make("Hopper-v5")
    env.reset(seed=3)
    reference.reset(seed=3)
    x0 = float(reference.unwrapped.data.qpos[0])
    rng = np.random.default_rng(0)
    rewards = []
    for _ in range(40):
        action = rng.uniform(-1, 1, size=3)
        _, r, term, trunc, _ = env.step(action)
        _, r_ref, *_ = reference.step(action)
        assert r == r_ref
        rewards.append(r)
        if term or trunc:
            break
    expected = sum(gamma**t * r for t, r in enumerate(rewards))
    assert env.discounted == pytest.approx(expected, rel=1e-12)
    assert env.distance == pytest.approx(float(reference.unwrapped.data.qpos[0]) - x0)
    assert env.distance != 0.0
    # a reset starts both measurements again
    env.reset(seed=4)
    assert env.discounted == 0.0 and env.distance == 0.0


def test_attack_summary_pairs_each_condition_with_the_same_runs_clean_line() -> None:
    summary = _load("attack_summary")
    text = "\n".join([
        "results/x/run_a seed 0, Hopper-v5, episodes with reset seeds 0-1, discounted at gamma 0.99",
        "  clean   eps 0     return   900.0  discounted  200.0  lengths [1000, 300]  distance (m) [18.2, 4.0]",
        "  min_q   eps 0.05  return  1000.0  discounted  150.0  lengths [1000, 1000]  distance (m) [14.0, 15.0]",
        "results/x/run_b seed 1, Hopper-v5, episodes with reset seeds 0-1, discounted at gamma 0.99",
        "  clean   eps 0     return   500.0  discounted  100.0  lengths [250, 260]  distance (m) [4.0, 4.1]",
        "  min_q   eps 0.05  return   700.0  discounted  120.0  lengths [400, 1000]  distance (m) [6.0, 13.0]",
        "results/x/run_c seed 0, Walker2d-v5, episodes with reset seeds 0-0",  # written before the discounted column
        "  clean   eps 0     return   572.0  lengths [165]  distance (m) [2.4]",
    ])
    rows = summary.rows(summary.read(text))
    assert rows[2:] == [
        "| Hopper-v5 | clean | 2 | 100.0-200.0 (150.0) | - | 700 | 1 of 4 | 18.2-18.2 | 250-300 |",
        "| Hopper-v5 | min_q eps 0.05 | 2 | 120.0-150.0 (135.0) | 1 of 2 | 850 | 3 of 4 | 13.0-15.0 | 400-400 |",
        "| Walker2d-v5 | clean | 1 | - | - | 572 | 0 of 1 | - | 165-165 |",
    ]


def test_redo_robustness_finds_each_finished_trials_sweeps_of_the_perturbation(tmp_path: Path) -> None:
    redo = _load("redo_robustness")
    mass = '{"dynamics": "mass", "episodes": 10, "ratios": [0.5, 1.0], "seed": 0}'
    attack = '{"attack": "min_q", "episodes": 10, "eps": [0.0, 0.1], "seed": 0}'
    for name, sweeps in (("b", [attack, mass]), ("a", [mass]), ("c", [attack])):
        (tmp_path / "trials" / name).mkdir(parents=True)
        (tmp_path / "trials" / name / "DONE").write_text(json.dumps({"name": name, "train": {}, "scores": [],
                                                                    "robustness": sweeps}))
    (tmp_path / "trials" / "training").mkdir()  # no DONE yet: not a target
    assert redo.redo_targets(tmp_path, "mass") == [(tmp_path / "trials" / "a", mass), (tmp_path / "trials" / "b", mass)]
    assert [d.name for d, _ in redo.redo_targets(tmp_path, "min_q")] == ["b", "c"]
    assert redo.redo_targets(tmp_path, "friction") == []
    redo.record_redo(tmp_path / "trials" / "a", mass, "why", 12.34)
    marker = json.loads((tmp_path / "trials" / "a" / "DONE").read_text())
    assert marker["robustness"] == [mass]
    assert [(e["sweep"], e["reason"], e["seconds"]) for e in marker["robustness_redone"]] == [(mass, "why", 12.3)]


def _antmaze_trace(rollouts, points: list[tuple[float, float]], quaternion: list[float]):
    xy = np.concatenate([np.linspace(a, b, 20) for a, b in zip(points[:-1], points[1:])])
    last = np.zeros(29)
    last[:2], last[3:7] = xy[-1], quaternion
    return rollouts.Trace(xy=xy, last_obs=last, goal=np.array([0.0, 8.0]))


def test_antmaze_rollouts_summary_on_hand_made_umaze_episodes() -> None:
    from raorl.envs.maze import MAZES, Frame

    rollouts = _load("antmaze_rollouts")
    frame = Frame(MAZES["umaze"], d4rl=True)
    # D4RL's umaze frame: cell (r, c) is centred at (4c - 4, 4r - 4); start (1, 1) = (0, 0), goal (3, 1) = (0, 8),
    # shortest path (1,1) (1,2) (1,3) (2,3) (3,3) (3,2) (3,1)
    stopped = rollouts.summarise(_antmaze_trace(rollouts, [(0, 0), (8, 0)], [1, 0, 0, 0]), frame)
    assert (stopped.reached, stopped.path_progress, stopped.path_length, stopped.upright) == (False, 2, 7, True)
    assert stopped.closest == pytest.approx(8.0)
    arrived = rollouts.summarise(_antmaze_trace(rollouts, [(0, 0), (8, 0), (8, 8), (0, 8)], [0, 1, 0, 0]), frame)
    assert (arrived.reached, arrived.path_progress, arrived.upright) == (True, 6, False)
    assert arrived.closest == pytest.approx(0.0, abs=1e-9)
    # the start cell counts even when the torso never leaves it
    still = rollouts.summarise(_antmaze_trace(rollouts, [(0, 0), (0.5, 0.5)], [1, 0, 0, 0]), frame)
    assert still.path_progress == 0


def test_antmaze_rollouts_follow_the_evaluation_task_to_its_time_limit() -> None:
    rollouts = _load("antmaze_rollouts")
    traces = rollouts.rollout("raorl/antmaze-umaze-v2", lambda obs: np.zeros((len(obs), 8), np.float32), 1, 0)
    (trace,) = traces
    assert trace.xy.shape == (701, 2)  # reset + D4RL's 700 umaze steps, the goal never reached
    np.testing.assert_allclose(trace.xy[0], [0.0, 0.0], atol=0.11)  # cell (1, 1) with D4RL's reset noise
    assert trace.goal[1] > 4.0


def test_antmaze_rollouts_start_cell_counts_staying_and_leaving_transitions() -> None:
    from raorl.envs.maze import MAZES, Frame

    rollouts = _load("antmaze_rollouts")
    frame = Frame(MAZES["umaze"], d4rl=True)  # evaluation start (1, 1) at (0, 0); (1, 2) at (4, 0)
    stays = np.zeros((4, 29))  # an ant commanded to the start cell, staying: 3 transitions there
    leaves = np.zeros((4, 29))
    leaves[:, 0] = [0.0, 1.0, 3.0, 5.0]  # commanded elsewhere: 2 transitions in the cell, the second leaves it
    elsewhere = np.zeros((3, 29))
    elsewhere[:, 0] = 8.0  # never in the start cell
    cell = rollouts.start_cell([stays, leaves, elsewhere], [(1, 1), (3, 1), (3, 1)], frame)
    assert (cell.transitions, cell.commanded_here, cell.leaving) == (5, 3, 1)


def _friction_pairs(scores: dict[bool, dict[float, list[float]]]) -> list:
    """(run, record) pairs as robustness_curves reads them: adversary -> ratio -> each seed's score."""
    from types import SimpleNamespace

    from raorl.report.runs import Method
    from raorl.robustness import Condition

    pairs = []
    for adversary, by_ratio in scores.items():
        run = SimpleNamespace(dataset="raorl/antmaze/umaze-v0", method=Method("rebrac", adversary),
                              run_dir=Path(f"umaze__{'raorl' if adversary else 'base'}"))
        for ratio, per_seed in by_ratio.items():
            pairs += [(run, SimpleNamespace(condition=Condition("friction", friction_ratio=ratio), seed=s,
                                            score_mean=v)) for s, v in enumerate(per_seed)]
    return pairs


def test_robustness_compare_means_probability_and_verdict() -> None:
    compare = _load("robustness_compare").compare
    pairs = _friction_pairs({
        # ratio 1 lies outside the levels compared, 2.5 is RAORL's only: neither counts
        True: {1.0: [0.0] * 3, 2.0: [100.0, 90.0, 80.0], 2.5: [0.0] * 3, 3.0: [80.0, 70.0, 90.0]},
        False: {1.0: [100.0] * 3, 2.0: [60.0, 80.0, 100.0], 3.0: [80.0, 70.0, 90.0]},
    })
    text = "\n".join(compare(pairs, "RAORL", "ReBRAC", 1.5, 4.0))
    assert "magnitudes 2, 3" in text
    assert "| 2 | 90.0 ± 8.2 | 80.0 ± 16.3 |" in text
    # per agent (seeds 0-2) the mean over ratios 2 and 3: RAORL 90, 80, 85; ReBRAC 70, 75, 95
    assert "RAORL: mean over these magnitudes per agent 90.0, 80.0, 85.0 (mean 85.0)" in text
    assert "ReBRAC: mean over these magnitudes per agent 70.0, 75.0, 95.0 (mean 80.0)" in text
    # 6 of the 9 pairs favour RAORL
    assert "P(RAORL > ReBRAC) = 0.67 [" in text and "**inconclusive**" in text


def test_robustness_compare_holds_when_every_pair_favours_a() -> None:
    compare = _load("robustness_compare").compare
    pairs = _friction_pairs({True: {3.0: [90.0, 95.0, 100.0]}, False: {3.0: [50.0, 60.0, 70.0]}})
    text = "\n".join(compare(pairs, "RAORL", "ReBRAC", 3.0, 3.0))
    assert "P(RAORL > ReBRAC) = 1.00 [1.00, 1.00]: **held** (3 vs 3 agents)" in text
    assert compare(pairs, "RAORL", "ReBRAC", 4.0, 5.0) == []
    assert compare(pairs, "IQL+RA", "ReBRAC", 3.0, 3.0) == []
