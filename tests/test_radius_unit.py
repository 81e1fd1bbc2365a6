"""The adversary's radius unit (AdversaryConfig.radius_unit): mean |s'-s| (the paper's) or the state std,
through the train loop's init for every base algorithm, with and without state normalisation."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl import algos, train
from raorl.adversary import radius_scale
from raorl.commands.train import TrainConfig
from raorl.data import TransitionDataset
from raorl.data.dataset import next_actions_within

# obs dim 0: 0, 1, 3 (std sqrt(14)/3); dim 1: 5, 7, 5 (std sqrt(8)/3). mean |s'-s|: 2 and 4/3.
OBS = np.array([[0.0, 5.0], [1.0, 7.0], [3.0, 5.0]], np.float32)
NEXT = np.array([[1.0, 7.0], [3.0, 5.0], [6.0, 5.0]], np.float32)
STD, DIFF = np.array([np.sqrt(14) / 3, np.sqrt(8) / 3]), np.array([2.0, 4 / 3])


def hand_dataset() -> TransitionDataset:
    actions = np.zeros((3, 1), np.float32)
    ends = np.array([2, 3], np.int64)
    terminals = np.zeros(3, np.float32)
    terminals[ends - 1] = 1.0
    return TransitionDataset(
        observations=OBS, actions=actions, rewards=np.array([1.0, 2.0, 4.0], np.float32), next_observations=NEXT,
        next_actions=next_actions_within(actions, ends), terminals=terminals, timeouts=np.zeros(3, np.float32),
        episode_starts=np.array([0, 2], np.int64), episode_ends=ends, env_id=None, ref_min_score=None,
        ref_max_score=None, name="hand", source="memory")


def initial_state(algo: str, **overrides: object) -> tuple[object, object, jax.Array, dict[str, jax.Array]]:
    ds = hand_dataset()
    acfg = algos.get_config(algo, "hopper-medium-v2", hidden_dims=(8, 8), batch_size=4, total_steps=10, **overrides)
    arrays, mean, std = train.prepare_arrays(ds, acfg)
    states, keys = train.init_states(algos.ALGOS[algo], acfg, 0, 1, ds, mean, std)
    return acfg, states, keys, {k: jnp.asarray(v) for k, v in arrays.items()}


EXPECTED = {  # eps_scale 0.1, by hand from the statistics above
    ("state_change", False): 0.1 * DIFF,
    ("state_change", True): 0.1 * DIFF / STD,  # 0.16036, 0.14142
    ("state_std", False): 0.1 * STD,  # 0.12472, 0.09428
    ("state_std", True): np.array([0.1, 0.1]),
}


@pytest.mark.parametrize(("unit", "normalize"), list(EXPECTED))
@pytest.mark.parametrize("algo", list(algos.ALGOS))
def test_radius_in_network_units_by_hand(algo: str, unit: str, normalize: bool) -> None:
    _, states, _, _ = initial_state(algo, eps_scale=0.1, radius_unit=unit, normalize_states=normalize)
    np.testing.assert_allclose(np.asarray(states.adv_eps[0]), EXPECTED[(unit, normalize)], rtol=1e-5)


def test_radius_scale_picks_the_unit_and_refuses_others() -> None:
    assert radius_scale("state_change", DIFF, STD) is DIFF
    assert radius_scale("state_std", DIFF, STD) is STD
    with pytest.raises(ValueError, match="radius_unit='std'"):
        radius_scale("std", DIFF, STD)  # type: ignore[arg-type]


def test_unknown_unit_is_refused_naming_the_field() -> None:
    with pytest.raises(ValueError, match="radius_unit"):
        algos.get_config("rebrac", "hopper-medium-v2", radius_unit="std")


@pytest.mark.parametrize("algo", list(algos.ALGOS))
def test_eps_zero_in_state_std_units_trains_the_base_algorithm_bit_for_bit(algo: str) -> None:
    base_cfg, base, keys, data = initial_state(algo, adversary=False)
    raorl_cfg, raorl, _, _ = initial_state(algo, eps_scale=0.0, radius_unit="state_std", alpha=0.5)
    after_base, _, base_metrics = train.train_chunk(base, keys, data, algo, base_cfg, 6)
    after_raorl, _, raorl_metrics = train.train_chunk(raorl, keys, data, algo, raorl_cfg, 6)
    nets = [n for n in ("actor", "critic", "critic_target", "actor_target", "value") if hasattr(after_base, n)]
    for name in nets:
        for x, y in zip(jax.tree_util.tree_leaves(getattr(after_base, name)),
                        jax.tree_util.tree_leaves(getattr(after_raorl, name))):
            np.testing.assert_array_equal(x, y, err_msg=name)
    np.testing.assert_array_equal(base_metrics["critic_loss"], raorl_metrics["critic_loss"])


def test_the_flag_reaches_the_config_and_is_recorded() -> None:
    cfg = TrainConfig(dataset="raorl/hopper/medium-expert-v0", eps=0.03, eps_unit="state_std", steps=60_000)
    acfg = train.algo_config(cfg, cfg.dataset)
    assert (acfg.adversary.eps_scale, acfg.adversary.radius_unit) == (0.03, "state_std")
    default = train.algo_config(TrainConfig(dataset="raorl/hopper/medium-expert-v0", steps=60_000), cfg.dataset)
    assert default.adversary.radius_unit == "state_change"  # the paper's unit stays the default
