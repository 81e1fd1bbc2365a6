"""raorl.evaluation: the one place environments are built, lock-step episodes, normalised scores."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from raorl import evaluation
from raorl.evaluation import make_env, normalized_score, run_episodes


def test_halfcheetah_builds_without_gymnasiums_deprecation_notice(capfd: pytest.CaptureFixture) -> None:
    env = make_env("HalfCheetah-v5")
    env.close()
    out, err = capfd.readouterr()
    assert "settotalmass" not in out + err
    assert mujoco.get_mju_user_warning() is None  # MuJoCo's own handler is back


def test_other_mujoco_warnings_reach_the_handler_in_place(monkeypatch: pytest.MonkeyPatch) -> None:
    heard: list[str] = []
    mujoco.set_mju_user_warning(heard.append)
    try:
        def make(env_id: str, **kwargs):  # a model compile that warns twice
            mujoco.get_mju_user_warning()("compiler attribute 'settotalmass' is deprecated and will be removed")
            mujoco.get_mju_user_warning()("Nan, Inf or huge value in QACC at DOF 0")
            return env_id

        monkeypatch.setattr(evaluation.gym, "make", make)
        assert make_env("X-v0") == "X-v0"
        assert heard == ["Nan, Inf or huge value in QACC at DOF 0"]
        assert mujoco.get_mju_user_warning() == heard.append
    finally:
        mujoco.set_mju_user_warning(None)


def test_episodes_are_seeded_one_by_one() -> None:
    def policy(obs: np.ndarray) -> np.ndarray:
        return np.zeros((len(obs), 3), np.float32)

    three = run_episodes(lambda: make_env("Hopper-v5"), policy, 3, seed=7)
    last = run_episodes(lambda: make_env("Hopper-v5"), policy, 1, seed=9)
    assert three.returns[2] == last.returns[0] and three.lengths[2] == last.lengths[0]


def test_observer_sees_every_observation_of_every_episode() -> None:
    seen: dict[int, list[np.ndarray]] = {}

    def policy(obs: np.ndarray) -> np.ndarray:
        return np.zeros((len(obs), 3), np.float32)

    stats = run_episodes(lambda: make_env("Hopper-v5"), policy, 2, seed=7,
                         observe=lambda i, o, info: seen.setdefault(i, []).append(o.copy()))
    assert sorted(seen) == [0, 1]
    # the reset observation, then one per step
    assert [len(seen[i]) for i in (0, 1)] == [int(n) + 1 for n in stats.lengths]
    env = make_env("Hopper-v5")
    np.testing.assert_array_equal(seen[1][0], env.reset(seed=8)[0])
    env.close()
    assert not np.array_equal(seen[0][0], seen[1][0])


def test_normalized_score_by_hand() -> None:
    np.testing.assert_allclose(normalized_score(np.array([-20.0, 3234.3, 1607.0]), -20.0, 3234.3),
                               [0.0, 100.0, 100 * 1627.0 / 3254.3])
