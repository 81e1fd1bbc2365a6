"""RORL on SAC-N: its perturbations, its pairing of Q smoothing, and how its three terms attach to SAC-N's update."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl.algos import get_config, rorl, sac_n
from raorl.report.runs import Method

from tests.algos.test_algos import ACT_DIM, OBS_DIM, fresh_state, leaves_equal, random_batches, run_updates, tiny_config


def test_ball_offsets_fill_the_ball_and_are_shared_by_the_batch() -> None:
    offsets = rorl.ball_offsets(jax.random.PRNGKey(0), 50, OBS_DIM, 0.01)
    assert offsets.shape == (50, OBS_DIM)
    assert float(jnp.abs(offsets).max()) <= 0.01 and float(jnp.abs(offsets).max()) > 0.009
    obs = jnp.arange(2 * OBS_DIM, dtype=jnp.float32).reshape(2, OBS_DIM)
    noised = rorl.perturbed(obs, offsets[:3])
    # state-major: row b * K + k is s_b + delta_k, the same three offsets for both states
    np.testing.assert_allclose(noised[4], obs[1] + offsets[1], rtol=1e-6)
    np.testing.assert_allclose(noised[:3] - obs[0], noised[3:] - obs[1], atol=1e-6)


def test_q_smoothing_pairing() -> None:
    q = jnp.array([[10.0, 20.0, 30.0]])  # one critic, B = 3
    # K = 2: rows are (b, k) = (0,0) (0,1) (1,0) (1,1) (2,0) (2,1)
    np.testing.assert_array_equal(rorl.paired_clean(q, 2, "same_state"), [[10, 10, 20, 20, 30, 30]])
    # RORL's code: row r meets the clean value of state r mod B
    np.testing.assert_array_equal(rorl.paired_clean(q, 2, "tiled"), [[10, 20, 30, 10, 20, 30]])
    with pytest.raises(ValueError, match="q_smooth_pairing"):
        rorl.paired_clean(q, 2, "other")


def rorl_config(**overrides):
    return tiny_config("rorl", adversary=False, **overrides)


def test_rorl_without_its_terms_is_sac_n_bit_for_bit() -> None:
    off = rorl_config(policy_smooth_reg=0.0, q_smooth_reg=0.0, q_ood_reg=0.0)
    base = tiny_config("sac_n", adversary=False, num_critics=off.num_critics)
    assert {f.name: getattr(off, f.name) for f in dataclasses.fields(base)} == dataclasses.asdict(base) | {
        "adversary": off.adversary}
    state, batches = fresh_state("sac_n", base), random_batches(2)
    sac, _ = run_updates(state, "sac_n", base, batches)
    plain, _ = run_updates(state, "rorl", off, batches)
    assert leaves_equal(sac[-1], plain[-1])


def test_each_rorl_term_changes_its_network() -> None:
    cfg = rorl_config()
    state, batches = fresh_state("rorl", cfg), random_batches(2)
    _, (metrics, _) = run_updates(state, "rorl", cfg, batches)
    for name in ("policy_smooth_loss", "q_smooth_loss", "q_ood_loss"):
        assert float(metrics[name]) > 0.0, name
    assert float(metrics["q_ood_uncertainty_reg"]) == pytest.approx(cfg.q_ood_uncertainty_reg)
    # weights of 1 (the published q_smooth_reg of 1e-4 is below float32's resolution of Adam's first steps here)
    only = {"policy": dict(policy_smooth_reg=1.0, q_smooth_reg=0.0, q_ood_reg=0.0),
            "q": dict(policy_smooth_reg=0.0, q_smooth_reg=1.0, q_ood_reg=0.0),
            "ood": dict(policy_smooth_reg=0.0, q_smooth_reg=0.0, q_ood_reg=1.0)}
    sac, _ = run_updates(state, "rorl", rorl_config(policy_smooth_reg=0.0, q_smooth_reg=0.0, q_ood_reg=0.0), batches)
    for term, overrides in only.items():
        one, _ = run_updates(state, "rorl", rorl_config(**overrides), batches)
        # the policy term moves the actor only; the critic terms move the critics only
        assert leaves_equal(one[-1].actor, sac[-1].actor) == (term != "policy"), term
        assert leaves_equal(one[-1].critic, sac[-1].critic) == (term == "policy"), term


def test_ood_weight_decays_per_update() -> None:
    cfg = rorl_config(q_ood_uncertainty_reg=2.0, q_ood_uncertainty_reg_min=1.5, q_ood_uncertainty_decay=0.25)
    state = fresh_state("rorl", cfg)
    _, metrics = run_updates(state, "rorl", cfg, random_batches(4))
    assert [float(m["q_ood_uncertainty_reg"]) for m in metrics] == [2.0, 1.75, 1.5, 1.5]


def test_rorl_config_rules() -> None:
    with pytest.raises(ValueError, match="must not exceed"):
        rorl_config(q_ood_uncertainty_reg=0.5, q_ood_uncertainty_reg_min=1.0)
    with pytest.raises(ValueError, match="at least 2 critics"):
        rorl_config(num_critics=1)


def test_published_settings_per_dataset() -> None:
    hopper = get_config("rorl", "raorl/hopper/medium-expert-v0")
    assert (hopper.num_samples, hopper.policy_smooth_eps, hopper.q_ood_eps, hopper.q_ood_uncertainty_reg,
            hopper.q_ood_uncertainty_reg_min, hopper.num_critics) == (20, 0.005, 0.01, 3.0, 1.0, 10)
    cheetah = get_config("rorl", "halfcheetah-medium-expert-v2")
    assert (cheetah.num_samples, cheetah.policy_smooth_eps, cheetah.q_ood_reg) == (10, 0.001, 0.0)
    walker = get_config("rorl", "walker2d-medium-expert-v2")
    assert (walker.policy_smooth_reg, walker.q_ood_reg, walker.q_ood_uncertainty_decay) == (1.0, 0.1, 0.0)
    attack = get_config("rorl", "walker2d-medium-v2", "rorl-attack")
    assert (attack.policy_smooth_eps, attack.q_smooth_eps, attack.q_ood_eps) == (0.07, 0.03, 0.03)
    # the attack settings exist for the medium level only; other levels keep the benchmark values
    assert get_config("rorl", "walker2d-expert-v2", "rorl-attack") == get_config("rorl", "walker2d-expert-v2")
    with pytest.raises(ValueError, match="rorl-attack"):
        get_config("rebrac", "walker2d-medium-v2", "rorl-attack")


def test_export_keeps_the_mean_head() -> None:
    cfg = tiny_config("sac_n", adversary=False)
    state = fresh_state("sac_n", cfg)
    params = sac_n.actor_params(state)
    kernels = [leaf for path, leaf in jax.tree_util.tree_leaves_with_path(params) if "kernel" in str(path[-1])]
    assert kernels[-1].shape == (8, ACT_DIM)
    from raorl.export import NumpyActor, actor_layers

    obs = np.random.default_rng(0).normal(size=(6, OBS_DIM)).astype(np.float32)
    numpy_actor = NumpyActor(actor_layers(params), np.zeros(OBS_DIM, np.float32), np.ones(OBS_DIM, np.float32))
    np.testing.assert_allclose(numpy_actor(obs), sac_n.act(state, obs, cfg), rtol=1e-5, atol=1e-6)


def test_labels_name_the_ensemble_size() -> None:
    assert Method("rorl", False).label() == "RORL-10"
    assert Method("rorl", False, overrides=("num_critics=2",)).label() == "RORL-2"
    assert Method("sac_n", True, overrides=("num_critics=2",)).base_label == "SAC-N-2+RA"
