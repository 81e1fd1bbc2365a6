"""One harness for every base algorithm, with the relaxed state adversary on and off."""

from __future__ import annotations

import dataclasses
from functools import partial
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl import algos
from raorl.adversary import AdversaryConfig
from raorl.algos import ALGOS, get_config, resolve_profile
from raorl.data.spec import KNOWN_LEVELS
from raorl.data.spec import parse as parse_spec
from raorl.checkpoint import load_state, save_state
from raorl.data import Batch

OBS_DIM, ACT_DIM, BATCH = 5, 3, 16
TD3_FAMILY = ("rebrac", "td3bc")
# Updates run eagerly (op by op): XLA compiles each primitive once for the whole session instead of
# every (algorithm, static config) pair, which keeps this module fast on a small CPU, and op-by-op
# execution makes bit-for-bit comparisons meaningful. test_jit_and_vmap_over_seeds covers jit.


SMALL_ENSEMBLE = {"sac_n": {"num_critics": 3}, "rorl": {"num_critics": 3, "num_samples": 4}}
"""SAC-N's and RORL's published 10 critics and 20 samples, cut for speed (still an ensemble with a std)."""


def tiny_config(algo: str, **overrides: Any) -> Any:
    """A hopper-medium config with tiny networks (overrides may change their sizes too)."""
    return get_config(algo, "hopper-medium-v2",
                      **{"hidden_dims": (8,), "batch_size": BATCH, "total_steps": 100, **SMALL_ENSEMBLE.get(algo, {}),
                         **overrides})


def base_config(algo: str) -> Any:
    return tiny_config(algo, adversary=False)


def raorl_config(algo: str, **overrides: Any) -> Any:
    return tiny_config(algo, **{"alpha": 0.5, "eps_scale": 0.5, **overrides})


def random_batches(n: int, seed: int = 1, size: int = BATCH) -> list[Batch]:
    rng = np.random.default_rng(seed)

    def one() -> Batch:
        return Batch(
            observations=rng.normal(size=(size, OBS_DIM)).astype(np.float32),
            actions=rng.uniform(-1, 1, (size, ACT_DIM)).astype(np.float32),
            rewards=rng.normal(size=size).astype(np.float32),
            next_observations=rng.normal(size=(size, OBS_DIM)).astype(np.float32),
            next_actions=rng.uniform(-1, 1, (size, ACT_DIM)).astype(np.float32),
            dones=(rng.uniform(size=size) < 0.1).astype(np.float32),
        )

    return [one() for _ in range(n)]


def fresh_state(algo: str, cfg: Any, seed: int = 0) -> Any:
    state_diff = np.linspace(0.1, 1.0, OBS_DIM, dtype=np.float32)
    return ALGOS[algo].init(jax.random.PRNGKey(seed), OBS_DIM, ACT_DIM, cfg, np.zeros(OBS_DIM), np.ones(OBS_DIM), state_diff)


def run_updates(state: Any, algo: str, cfg: Any, batches: list[Batch]) -> tuple[list[Any], list[dict[str, jax.Array]]]:
    """The states after each update and each update's metrics."""
    states, metrics = [state], []
    for batch in batches:
        state, m = ALGOS[algo].update(state, batch, cfg)
        states.append(state)
        metrics.append(m)
    return states, metrics


def leaves_equal(a: Any, b: Any) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))


@pytest.mark.parametrize("algo", list(ALGOS))
def test_updates_with_and_without_adversary(algo: str) -> None:
    # adv_eps is fixed at init from the config; the base update ignores it
    state, batches = fresh_state(algo, raorl_config(algo)), random_batches(2)
    runs = {name: run_updates(state, algo, cfg, batches) for name, cfg in
            (("base", base_config(algo)), ("raorl", raorl_config(algo)))}
    for name, (states, metrics) in runs.items():
        last = states[-1]
        assert int(last.step) == 2
        assert jax.tree_util.tree_structure(last) == jax.tree_util.tree_structure(state)
        for old_leaf, new_leaf in zip(jax.tree_util.tree_leaves(state), jax.tree_util.tree_leaves(last)):
            assert old_leaf.shape == new_leaf.shape and old_leaf.dtype == new_leaf.dtype
        for m in metrics:
            assert all(v.shape == () and bool(jnp.isfinite(v)) for v in m.values()), (name, m)
        assert not leaves_equal(state.critic, last.critic)
    # the base algorithm never relaxes its target; from the same state and batch the adversary
    # lowers the next-state value on average (a first-order step against it)
    assert all(float(m["adv_value_drop"]) == 0.0 for m in runs["base"][1])
    assert float(runs["raorl"][1][0]["adv_value_drop"]) > 0.0
    assert not leaves_equal(runs["base"][0][1].critic, runs["raorl"][0][1].critic)
    trained, cfg = runs["raorl"][0][-1], raorl_config(algo)
    obs = np.random.default_rng(2).normal(size=(7, OBS_DIM)).astype(np.float32)
    action = ALGOS[algo].act(trained, obs, cfg)
    assert action.shape == (7, ACT_DIM) and bool(jnp.all(jnp.abs(action) <= 1.0))
    assert ALGOS[algo].q_value(trained, obs, action, cfg).shape == (7,)


@pytest.mark.parametrize("neutral", [{"alpha": 1.0}, {"eps_scale": 0.0}], ids=["alpha=1", "eps=0"])
@pytest.mark.parametrize("algo", list(ALGOS))
def test_neutral_adversary_reproduces_the_base_algorithm_bit_for_bit(algo: str, neutral: dict[str, float]) -> None:
    cfg = raorl_config(algo, **neutral)
    state, batches = fresh_state(algo, cfg), random_batches(2)
    base, base_metrics = run_updates(state, algo, base_config(algo), batches)
    raorl, raorl_metrics = run_updates(state, algo, cfg, batches)
    # same PRNG splits, the clean value from the forward pass FGSM differentiates, adv(s') == s'
    # when eps = 0, and relax() returning the clean value exactly at alpha = 1 or equal terms
    for x, y in zip(jax.tree_util.tree_leaves(base[-1]), jax.tree_util.tree_leaves(raorl[-1])):
        np.testing.assert_array_equal(x, y)
    assert [float(m["critic_loss"]) for m in base_metrics] == [float(m["critic_loss"]) for m in raorl_metrics]
    assert all(float(m["adv_value_drop"]) == 0.0 for m in raorl_metrics)


@pytest.mark.parametrize("algo", TD3_FAMILY)
def test_delayed_actor_update(algo: str) -> None:
    cfg = base_config(algo)
    states, _ = run_updates(fresh_state(algo, cfg), algo, cfg, random_batches(3))
    for i, (before, after) in enumerate(zip(states, states[1:])):
        moved = i % cfg.policy_freq == 0
        assert not leaves_equal(before.critic, after.critic)
        for part in ("actor", "actor_opt", "actor_target", "critic_target"):
            assert leaves_equal(getattr(before, part), getattr(after, part)) != moved, (i, part)


def test_iql_updates_every_network_every_step() -> None:
    cfg = base_config("iql")
    (before, after), _ = run_updates(fresh_state("iql", cfg), "iql", cfg, random_batches(1))
    for part in ("actor", "critic", "critic_target", "value"):
        assert not leaves_equal(getattr(before, part), getattr(after, part)), part


# the train loop's shape of the update: jit of vmap over seeds (one object per algorithm, so equal
# static configs share a compilation across tests)
VMAPPED = {name: jax.jit(jax.vmap(m.update, in_axes=(0, None, None)), static_argnums=2) for name, m in ALGOS.items()}


def init_seeds(algo: str, cfg: Any, n: int = 2) -> Any:
    """States of ``n`` seeds along a leading axis, as the train loop builds them."""
    init = partial(ALGOS[algo].init, obs_dim=OBS_DIM, act_dim=ACT_DIM, cfg=cfg, obs_mean=np.zeros(OBS_DIM),
                   obs_std=np.ones(OBS_DIM), radius=np.linspace(0.1, 1.0, OBS_DIM, dtype=np.float32))
    return jax.vmap(init)(jax.random.split(jax.random.PRNGKey(0), n))


@pytest.mark.parametrize("algo", list(ALGOS))
def test_jit_and_vmap_over_seeds(algo: str) -> None:
    # ReBRAC's alpha = 1 compilation is reused by the next test
    cfg = raorl_config(algo, alpha=1.0) if algo == "rebrac" else raorl_config(algo)
    states = init_seeds(algo, cfg)
    batch = random_batches(1)[0]
    new, metrics = VMAPPED[algo](states, batch, cfg)
    assert metrics["critic_loss"].shape == (2,) and bool(jnp.all(jnp.isfinite(metrics["critic_loss"])))
    kernel = jax.tree_util.tree_leaves(new.critic)[-1]
    assert kernel.shape[0] == 2 and not np.array_equal(kernel[0], kernel[1])
    # each seed of the jitted, vmapped update equals the same seed updated alone, eagerly
    alone, _ = ALGOS[algo].update(jax.tree_util.tree_map(lambda x: x[1], states), batch, cfg)
    for x, y in zip(jax.tree_util.tree_leaves(alone), jax.tree_util.tree_leaves(new)):
        np.testing.assert_allclose(x, y[1], rtol=1e-5, atol=1e-6)


def test_jitted_alpha_one_matches_the_base_algorithm() -> None:
    # Under jit the base update and the RAORL update are two XLA programs, and XLA may lay out and
    # fuse the shared clean forward pass differently in each, so results can differ in the last bit
    # (observed: 1 ulp); bit-for-bit equality holds op by op (test above), here 1e-6 is the bound.
    algo, cfg = "rebrac", raorl_config("rebrac", alpha=1.0)
    states = init_seeds(algo, cfg)
    for batch in random_batches(2):
        base, _ = VMAPPED[algo](states, batch, base_config(algo))
        raorl, _ = VMAPPED[algo](states, batch, cfg)
        for x, y in zip(jax.tree_util.tree_leaves(base), jax.tree_util.tree_leaves(raorl)):
            np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-7)
        states = base


@pytest.mark.parametrize(
    ("algo", "variant"),
    [("rebrac", {"method": "pgd", "pgd_steps": 3, "pgd_random_start": True}),
     ("rebrac", {"action": "perturbed", "penalty_at": "perturbed"}),
     ("iql", {"method": "pgd", "pgd_steps": 3, "pgd_random_start": True})],
    ids=["rebrac-pgd", "rebrac-perturbed-action", "iql-pgd"],
)
def test_adversary_variants(algo: str, variant: dict[str, Any]) -> None:
    state, batches = fresh_state(algo, raorl_config(algo)), random_batches(1)
    (*_, fgsm), _ = run_updates(state, algo, raorl_config(algo), batches)
    (*_, other), metrics = run_updates(state, algo, raorl_config(algo, **variant), batches)
    assert all(bool(jnp.isfinite(v)) for m in metrics for v in m.values())
    assert float(metrics[0]["adv_value_drop"]) > 0.0
    assert not leaves_equal(fgsm.critic, other.critic)


@pytest.mark.parametrize("algo", list(ALGOS))
def test_act_and_q_value_normalise_raw_observations(algo: str) -> None:
    cfg = base_config(algo)
    module = ALGOS[algo]
    mean, std = jnp.arange(OBS_DIM, dtype=jnp.float32), jnp.linspace(0.5, 2.0, OBS_DIM)
    state = module.init(jax.random.PRNGKey(0), OBS_DIM, ACT_DIM, cfg, mean, std, jnp.ones(OBS_DIM))
    unit = state.replace(obs_mean=jnp.zeros(OBS_DIM), obs_std=jnp.ones(OBS_DIM))
    raw = jax.random.normal(jax.random.PRNGKey(1), (4, OBS_DIM)) * 3.0 + 1.0
    action = jnp.zeros((4, ACT_DIM))
    np.testing.assert_allclose(module.act(state, raw, cfg), module.act(unit, (raw - mean) / std, cfg), rtol=1e-6)
    np.testing.assert_allclose(module.q_value(state, raw, action, cfg), module.q_value(unit, (raw - mean) / std, action, cfg),
                               rtol=1e-6)
    # the adversary radius is measured in the same normalised units
    np.testing.assert_allclose(state.adv_eps, cfg.adversary.eps_scale / std if cfg.normalize_states else
                               jnp.full(OBS_DIM, cfg.adversary.eps_scale), rtol=1e-6)


@pytest.mark.parametrize("algo", list(ALGOS))
def test_state_checkpoint_round_trip(algo: str, tmp_path: Path) -> None:
    cfg = base_config(algo)
    (_, state), _ = run_updates(fresh_state(algo, cfg), algo, cfg, random_batches(1))
    save_state(tmp_path / "state.msgpack", state)
    restored = load_state(tmp_path / "state.msgpack", fresh_state(algo, cfg, seed=5))
    assert leaves_equal(state, restored) and restored.act_dim == ACT_DIM
    if algo in ("sac_n", "rorl"):  # the export cuts the output layer to the mean head (tests/algos/test_rorl.py)
        assert leaves_equal(ALGOS[algo].actor_params(restored), ALGOS[algo].actor_params(state))
    else:
        assert ALGOS[algo].actor_params(restored) is restored.actor


def test_clip_to_data_needs_bounds() -> None:
    cfg = tiny_config("rebrac", clip_to_data=True)
    with pytest.raises(ValueError, match="obs_bounds"):
        fresh_state("rebrac", cfg)
    low, high = -np.ones(OBS_DIM), np.full(OBS_DIM, 3.0)
    state = algos.rebrac.init(jax.random.PRNGKey(0), OBS_DIM, ACT_DIM, cfg, np.ones(OBS_DIM), np.full(OBS_DIM, 2.0),
                              np.ones(OBS_DIM), obs_bounds=(low, high))
    # the raw range in network units: (low - mean) / std, (high - mean) / std
    np.testing.assert_allclose(state.adv_low, -1.0)
    np.testing.assert_allclose(state.adv_high, 1.0)


# ---- get_config ---------------------------------------------------------------------------------


def test_get_config_reads_per_dataset_values() -> None:
    cfg = get_config("rebrac", "hopper-medium-replay-v2")
    assert (cfg.actor_bc, cfg.critic_bc) == (0.05, 0.5)
    assert (cfg.adversary.eps_scale, cfg.adversary.alpha, cfg.adversary.enabled) == (0.05, 0.9, True)
    assert get_config("rebrac", "raorl/hopper/medium-v0").adversary.eps_scale == 0.03
    walker = get_config("rebrac", "walker2d-random-v2")
    assert (walker.actor_bc, walker.critic_bc, walker.adversary.alpha) == (0.01, 0.0, 0.8)
    ant = get_config("rebrac", "D4RL/antmaze/medium-play-v1")
    assert (ant.actor_lr, ant.critic_lr, ant.batch_size, ant.gamma, ant.reward_scale) == (3e-4, 5e-5, 256, 0.999, 100.0)
    assert (ant.actor_bc, ant.critic_bc) == (0.001, 0.0005)
    pen = get_config("td3bc", "pen-cloned-v1")
    assert (pen.adversary.eps_scale, pen.adversary.alpha, pen.td3_alpha) == (0.01, 0.8, 2.5)
    iql_ant = get_config("iql", "antmaze-umaze-v2")
    assert (iql_ant.expectile, iql_ant.temperature, iql_ant.reward_bias, iql_ant.normalize_reward) == (0.9, 10.0, -1.0, False)
    assert get_config("iql", "halfcheetah-medium-v2").normalize_reward is True
    # unknown datasets fall back to the Config defaults
    assert get_config("rebrac", "my_data.hdf5") == algos.rebrac.Config()


def test_get_config_overrides() -> None:
    cfg = get_config("rebrac", "hopper-medium-v2", adversary=False, alpha=0.7, method="pgd", hidden_dims=[8, 8],
                     total_steps=1e3, actor_bc=1)
    assert cfg.adversary == dataclasses.replace(AdversaryConfig(), enabled=False, eps_scale=0.03, alpha=0.7, method="pgd")
    assert (cfg.hidden_dims, cfg.total_steps, cfg.actor_bc) == ((8, 8), 1000, 1.0)
    assert isinstance(cfg.total_steps, int) and isinstance(cfg.actor_bc, float)
    replaced = get_config("iql", "hopper-medium-v2", adversary=AdversaryConfig(alpha=0.6), eps_scale=0.2)
    assert (replaced.adversary.alpha, replaced.adversary.eps_scale) == (0.6, 0.2)
    hash(cfg)  # static jit argument


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"alpha": 1.5}, "alpha"),
        ({"alpha": -0.1}, "alpha"),
        ({"eps_scale": -0.01}, "eps_scale"),
        ({"actor_lr": 0.0}, "actor_lr"),
        ({"critic_lr": -1e-3}, "critic_lr"),
        ({"batch_size": 0}, "batch_size"),
        ({"batch_size": 2.5}, "batch_size"),
        ({"pgd_steps": 0}, "pgd_steps"),
        ({"method": "cw"}, "method"),
        ({"hidden_dims": "big"}, "hidden_dims"),
        ({"hidden_dims": []}, "hidden_dims"),
        ({"adversary": "yes"}, "adversary"),
        ({"learning_rate": 1e-3}, "learning_rate"),
        ({"expectile": 1.0}, "expectile"),
    ],
)
def test_get_config_rejects_bad_overrides(overrides: dict[str, Any], field: str) -> None:
    algo = "iql" if field == "expectile" else "rebrac"
    with pytest.raises(ValueError, match=rf"^overrides: field (adversary\.)?{field}(\.enabled)?: ") as info:
        get_config(algo, "hopper-medium-v2", **overrides)
    assert "\n" not in str(info.value)


def test_get_config_rejects_unknown_algo() -> None:
    with pytest.raises(ValueError, match="field algo: unknown algorithm 'cql'"):
        get_config("cql", "hopper-medium-v2")


def test_override_names_do_not_collide() -> None:
    for module in ALGOS.values():
        names = {f.name for f in dataclasses.fields(module.Config)}
        assert not names & algos.ADVERSARY_FIELDS


@pytest.mark.parametrize("algo", list(ALGOS))
def test_every_shipped_config_is_valid(algo: str) -> None:
    families = ("hopper", "halfcheetah", "walker2d", "antmaze", "pen", "hammer", "door", "relocate")
    for family in families:
        for level in KNOWN_LEVELS:
          for profile in algos.PROFILES:
            if algo in algos.PROFILE_ALGOS.get(profile, algos.ALGOS):
                get_config(algo, f"{family}-{level}-v2", profile)


def test_bad_yaml_names_the_file_and_field(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "configs" / "adversary").mkdir(parents=True)
    (tmp_path / "configs" / "rebrac").mkdir()
    bad = tmp_path / "configs" / "rebrac" / "hopper.yaml"
    bad.write_text("defaults: {actor_bc: 0.1}\nlevels:\n  medium: {critic_bc: -1.0}\n")
    monkeypatch.setattr(algos.resources, "files", lambda package: tmp_path)
    algos._read_yaml.cache_clear()
    try:
        assert get_config("rebrac", "hopper-expert-v2").actor_bc == 0.1
        with pytest.raises(ValueError, match=r"hopper.yaml: field critic_bc: .* than or equal to 0 \(got -1.0\)"):
            get_config("rebrac", "hopper-medium-v2")
        bad.write_text("defaults: {actor_bcc: 0.1}\n")
        algos._read_yaml.cache_clear()
        with pytest.raises(ValueError, match=r"hopper.yaml: field actor_bcc: unknown field; known: .*actor_bc,"):
            get_config("rebrac", "hopper-medium-v2")
    finally:
        algos._read_yaml.cache_clear()


def test_profile_sections_layer_over_corl_values(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "configs" / "adversary").mkdir(parents=True)
    (tmp_path / "configs" / "rebrac").mkdir()
    path = tmp_path / "configs" / "rebrac" / "hopper.yaml"
    path.write_text("defaults: {actor_bc: 0.01, critic_bc: 0.01}\n"
                    "profiles:\n  cpu-60k:\n    defaults: {actor_lr: 0.0003}\n    levels:\n      medium: {actor_bc: 0.1}\n")
    monkeypatch.setattr(algos.resources, "files", lambda package: tmp_path)
    algos._read_yaml.cache_clear()
    try:
        corl = get_config("rebrac", "raorl/hopper/medium-v0", "d4rl-1m")
        cpu = get_config("rebrac", "raorl/hopper/medium-v0", "cpu-60k")
        assert (corl.actor_bc, corl.critic_bc, corl.actor_lr) == (0.01, 0.01, 1e-3)
        assert (cpu.actor_bc, cpu.critic_bc, cpu.actor_lr) == (0.1, 0.01, 3e-4)
        # a level the profile does not list keeps CORL's values but takes the profile's defaults
        other = get_config("rebrac", "raorl/hopper/expert-v0", "cpu-60k")
        assert (other.actor_bc, other.actor_lr) == (0.01, 3e-4)
        # flags win over both
        assert get_config("rebrac", "raorl/hopper/medium-v0", "cpu-60k", actor_bc=0.5).actor_bc == 0.5
        path.write_text("profiles:\n  gpu-2m: {defaults: {actor_bc: 0.1}}\n")
        algos._read_yaml.cache_clear()
        with pytest.raises(ValueError, match=r"hopper.yaml: field profiles.gpu-2m: Input should be 'cpu-60k'"):
            get_config("rebrac", "hopper-medium-v2")
    finally:
        algos._read_yaml.cache_clear()
    with pytest.raises(ValueError, match="field profile: unknown profile 'fast'"):
        get_config("rebrac", "hopper-medium-v2", "fast")


@pytest.mark.parametrize(
    ("dataset", "steps", "profile", "expected"),
    [
        ("raorl/hopper/medium-v0", 60_000, "auto", "cpu-60k"),
        ("raorl/hopper/medium-small-v0", 10_000, "auto", "cpu-60k"),
        ("raorl/hopper/medium-v0", 1_000_000, "auto", "d4rl-1m"),
        ("hopper-medium-v2", 60_000, "auto", "d4rl-1m"),
        ("/data/hopper-medium-v2.hdf5", 60_000, "auto", "d4rl-1m"),
        ("D4RL/antmaze/umaze-v1", 60_000, "auto", "d4rl-1m"),
        ("raorl/hopper/medium-v0", 60_000, "d4rl-1m", "d4rl-1m"),
        ("hopper-medium-v2", 60_000, "cpu-60k", "cpu-60k"),
    ],
)
def test_resolve_profile(dataset: str, steps: int, profile: str, expected: str) -> None:
    assert resolve_profile(profile, parse_spec(dataset), steps) == expected


def test_shipped_cpu_profile_differs_from_corl_only_where_tuned() -> None:
    for family in ("hopper", "halfcheetah", "walker2d"):
        for level in ("medium", "medium-replay", "medium-expert"):
            corl = get_config("rebrac", f"raorl/{family}/{level}-v0", "d4rl-1m")
            cpu = get_config("rebrac", f"raorl/{family}/{level}-v0", "cpu-60k")
            assert cpu.batch_size == 256 and corl.batch_size == 1024
            assert dataclasses.replace(cpu, actor_bc=corl.actor_bc, critic_bc=corl.critic_bc, batch_size=1024) == corl
    # the -small datasets may carry their own values (the quick start's), else their level's
    assert get_config("rebrac", "raorl/hopper/medium-small-v0", "cpu-60k").actor_bc == 0.3
    assert get_config("rebrac", "raorl/hopper/medium-small-v0", "d4rl-1m").actor_bc == 0.01
