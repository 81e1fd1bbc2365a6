"""Observation attacks, changed dynamics, resumable result files and plots (raorl.robustness)."""

from __future__ import annotations

import csv
import dataclasses
import json
from functools import partial
from pathlib import Path

import flax.linen as nn
import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from raorl import robustness as rb
from raorl.evaluation import run_episodes
from raorl.networks import MLP, CriticEnsemble
from raorl.robustness import (
    Agent,
    AttackConfig,
    Condition,
    RobustnessRecord,
    ResultsError,
    evaluate_point,
    evaluate_robustness,
    load_results,
    make_perturbed_env,
    perturb_observations,
    plot_mass_friction_heatmap,
    plot_robustness,
    robustness_conditions,
    write_results,
)
from raorl.robustness_grid import DEFAULT_ATTACK_STEPS, RobustnessGrid

ENV = "Hopper-v5"
OBS_DIM, ACT_DIM = 11, 3
STEPS = 25  # episode cap: enough for attacks to change returns, short enough for a fast suite
ACTOR = MLP((16, 16), ACT_DIM, out_scale=None)
CRITIC = CriticEnsemble((16, 16), num_critics=2)
ALL_ATTACKS = [AttackConfig("random"), AttackConfig("min_q", "first"), AttackConfig("min_q", "zero"),
               AttackConfig("action_diff", "first"), AttackConfig("action_diff", "zero")]


def _act(params: dict, obs: jax.Array) -> jax.Array:
    return jnp.tanh(ACTOR.apply(params, obs))


def _q(params: dict, obs: jax.Array, action: jax.Array) -> jax.Array:
    return CRITIC.apply(params, obs, action).min(axis=0)


def _random_params(rng: np.random.Generator, module: nn.Module, *inputs: jax.Array) -> dict:
    """Fan-in scaled normal weights in the module's parameter tree (numpy draws: flax's own init
    compiles a threefry kernel per weight shape, which costs seconds on a busy CPU)."""
    shapes = jax.eval_shape(module.init, jax.random.key(0), *inputs)
    scale = lambda s: 1 / np.sqrt(s.shape[-2]) if len(s.shape) >= 2 else 0.1  # noqa: E731
    return jax.tree.map(lambda s: (scale(s) * rng.standard_normal(s.shape)).astype(np.float32), shapes)


def tiny_agent(run_dir: str, seed: int) -> Agent:
    """A random flax actor and critic ensemble; deterministic in (run_dir, seed), so it is also the
    loader that spawned workers use to rebuild it."""
    rng = np.random.default_rng(seed)
    actor_params = _random_params(rng, ACTOR, jnp.zeros((1, OBS_DIM)))
    critic_params = _random_params(rng, CRITIC, jnp.zeros((1, OBS_DIM)), jnp.zeros((1, ACT_DIM)))
    return Agent(name=Path(run_dir).name, algo="rebrac", seed=seed, act=partial(_act, actor_params),
                 q=partial(_q, critic_params), env_id=ENV, ref_min=-20.272305, ref_max=3234.3,
                 obs_std=np.linspace(0.1, 2.0, OBS_DIM).astype(np.float32), run_dir=run_dir)


@pytest.fixture(scope="module")
def agent() -> Agent:
    return tiny_agent("runs/tiny", 0)


def clean_returns(agent: Agent, episodes: int, seed: int) -> np.ndarray:
    make = partial(gym.make, ENV, max_episode_steps=STEPS)
    return run_episodes(make, jax.jit(agent.act), episodes, seed).returns


# --------------------------------------------------------------------------- observation attacks


@pytest.mark.parametrize("cfg", ALL_ATTACKS, ids=lambda c: f"{c.kind}-{c.order}")
def test_eps_zero_is_the_clean_evaluation_bit_for_bit(agent: Agent, cfg: AttackConfig) -> None:
    (condition,) = robustness_conditions(cfg.kind, eps=[0.0], attack_order=cfg.order, attack_steps=cfg.steps)
    assert condition.attack() == cfg
    record = evaluate_point(agent, condition, episodes=2, seed=3, max_episode_steps=STEPS)
    np.testing.assert_array_equal(np.array(record.returns), clean_returns(agent, 2, 3))


def test_an_attack_changes_returns(agent: Agent) -> None:
    record = evaluate_point(agent, Condition("random", eps=0.2), episodes=2, seed=3, max_episode_steps=STEPS)
    assert not np.array_equal(np.array(record.returns), clean_returns(agent, 2, 3))


def test_attack_noise_of_an_episode_depends_only_on_seed_episode_and_step(agent: Agent) -> None:
    obs = np.random.default_rng(0).standard_normal((2, OBS_DIM)).astype(np.float32)
    alone = rb.ObservationAttack(agent, AttackConfig("random"), 0.1, n_episodes=2, seed=7)
    beside = rb.ObservationAttack(agent, AttackConfig("random"), 0.1, n_episodes=2, seed=7)
    steps = [(beside(obs, np.array([0, 1])), alone(obs[1:], np.array([1]))) for _ in range(2)]
    # episode 1 sees the same noise whether it runs alone or beside episode 0, and new noise each step
    for with_other, on_its_own in steps:
        np.testing.assert_array_equal(with_other[1], on_its_own[0])
        assert not np.array_equal(with_other[1], obs[1])
    assert not np.array_equal(steps[0][1], steps[1][1])


# An actor and critic with a known form: pi(s) = tanh(s W), Q(s, a) = c . a + |s|^2.
W = np.random.default_rng(0).standard_normal((OBS_DIM, ACT_DIM)).astype(np.float32) / 2
C = np.array([1.0, -2.0, 0.5], np.float32)
BATCH = 64  # one batch shape for every direct attack call, so each attack compiles once


def _lin_act(obs: jax.Array) -> jax.Array:
    return jnp.tanh(obs @ W)


def _lin_q(obs: jax.Array, action: jax.Array) -> jax.Array:
    return action @ C + jnp.sum(obs**2, axis=-1)


@settings(max_examples=15, deadline=None)
@given(eps=st.floats(0.0, 2.0), data_seed=st.integers(0, 2**16))
def test_every_attacked_observation_stays_in_its_ball(agent: Agent, eps: float, data_seed: int) -> None:
    rng = np.random.default_rng(data_seed)
    obs = (3.0 * rng.standard_normal((BATCH, OBS_DIM))).astype(np.float32)
    radius = np.float32(eps) * agent.obs_std
    keys = jax.random.split(jax.random.key(data_seed), BATCH)
    for cfg in ALL_ATTACKS:
        adv = np.asarray(perturb_observations(keys, jnp.asarray(obs), jnp.asarray(radius), _lin_act, _lin_q, cfg))
        assert adv.shape == obs.shape and adv.dtype == np.float32
        assert np.all(adv >= obs - radius) and np.all(adv <= obs + radius), cfg


def _attacked(cfg: AttackConfig, eps: float = 0.3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    obs = np.random.default_rng(1).standard_normal((BATCH, OBS_DIM)).astype(np.float32)
    radius = np.full(OBS_DIM, eps, np.float32)
    keys = jax.random.split(jax.random.key(0), BATCH)
    adv = np.asarray(perturb_observations(keys, jnp.asarray(obs), jnp.asarray(radius), _lin_act, _lin_q, cfg))
    return obs, adv, radius


def test_fgsm_step_is_minus_eps_sign_of_the_gradient() -> None:
    obs, adv, radius = _attacked(AttackConfig("min_q", "first", steps=1))
    # d/ds~ c . tanh(s~ W) = W (c * (1 - tanh^2(s W))) at s~ = s (paper Eq. 5, Q at the true state)
    grad = (C * (1 - np.tanh(obs @ W) ** 2)) @ W.T
    np.testing.assert_allclose(adv, obs - radius * np.sign(grad), rtol=0, atol=1e-6)


@pytest.mark.parametrize("order", ["first", "zero"])
def test_min_q_attack_lowers_q_more_than_random(order: str) -> None:
    obs, adv, _ = _attacked(AttackConfig("min_q", order))
    _, rand, _ = _attacked(AttackConfig("random"))
    q_attack = np.asarray(_lin_q(obs, _lin_act(adv))).mean()
    q_random = np.asarray(_lin_q(obs, _lin_act(rand))).mean()
    q_clean = np.asarray(_lin_q(obs, _lin_act(obs))).mean()
    assert q_attack < q_random - 0.5 and q_attack < q_clean - 0.5


@pytest.mark.parametrize("order", ["first", "zero"])
def test_action_diff_attack_moves_the_action_more_than_random(order: str) -> None:
    obs, adv, _ = _attacked(AttackConfig("action_diff", order))
    _, rand, _ = _attacked(AttackConfig("random"))
    moved = lambda x: np.sum((np.tanh(x @ W) - np.tanh(obs @ W)) ** 2, axis=-1).mean()  # noqa: E731
    assert moved(adv) > 1.5 * moved(rand)


# --------------------------------------------------------------------------- changed dynamics


def _model_arrays(env: gym.Env) -> dict[str, np.ndarray]:
    m = env.unwrapped.model
    return {"body_mass": m.body_mass.copy(), "geom_friction": m.geom_friction.copy(),
            "gravity": m.opt.gravity.copy(), "body_inertia": m.body_inertia.copy()}


def _rollout(env: gym.Env, steps: int = 40) -> np.ndarray:
    obs, _ = env.reset(seed=5)
    actions = np.random.default_rng(5).uniform(-1, 1, (steps, ACT_DIM))
    trajectory = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        trajectory.append(obs)
    return np.array(trajectory)


@pytest.mark.parametrize("dynamics", ["mass", "friction", "gravity", "mass_friction"])
def test_ratio_one_leaves_the_model_unchanged(dynamics: str) -> None:
    (condition,) = robustness_conditions(dynamics=dynamics, ratios=[1.0])
    nominal, scaled = gym.make(ENV), make_perturbed_env(ENV, condition)
    scaled.reset(seed=0)
    for name, value in _model_arrays(nominal).items():
        np.testing.assert_array_equal(_model_arrays(scaled)[name], value, err_msg=name)
    np.testing.assert_array_equal(_rollout(scaled), _rollout(nominal))


@pytest.mark.parametrize("dynamics, field", [("mass", "body_mass"), ("friction", "geom_friction"),
                                             ("gravity", "gravity")])
def test_ratio_two_changes_what_the_simulator_uses(dynamics: str, field: str) -> None:
    (condition,) = robustness_conditions(dynamics=dynamics, ratios=[2.0])
    nominal, scaled = gym.make(ENV), make_perturbed_env(ENV, condition)
    base = _model_arrays(nominal)
    for _ in range(3):  # resets re-apply from the nominal values, never compound
        scaled.reset(seed=0)
    arrays = _model_arrays(scaled)
    for name, value in base.items():
        np.testing.assert_array_equal(arrays[name], 2 * value if name == field else value, err_msg=name)
    assert not np.allclose(_rollout(scaled), _rollout(nominal))


def test_scaled_masses_recompute_the_derived_constants() -> None:
    # the model must be the one an XML with these masses compiles to: subtree masses and the centre of mass
    # MuJoCo computes follow the new masses (writing body_mass alone leaves both at the nominal model's)
    (condition,) = robustness_conditions(dynamics="mass", ratios=[2.0])
    nominal, scaled = gym.make(ENV), make_perturbed_env(ENV, condition)
    scaled.reset(seed=0)
    m, d = scaled.unwrapped.model, scaled.unwrapped.data
    np.testing.assert_allclose(m.body_subtreemass, 2 * nominal.unwrapped.model.body_subtreemass, rtol=1e-12)
    assert not np.allclose(m.dof_invweight0, nominal.unwrapped.model.dof_invweight0)
    scaled.step(np.zeros(ACT_DIM))
    bodies = np.arange(1, m.nbody)  # the torso (body 1) is the root of every other body of Hopper
    true_com = (m.body_mass[bodies, None] * d.xipos[bodies]).sum(axis=0) / m.body_mass[bodies].sum()
    np.testing.assert_allclose(d.subtree_com[1], true_com, atol=1e-12)


def test_mass_friction_is_the_full_grid() -> None:
    grid = robustness_conditions(dynamics="mass_friction", ratios=[0.5, 1.5])
    assert [(c.mass_ratio, c.friction_ratio, c.magnitude) for c in grid] == [
        (0.5, 0.5, None), (0.5, 1.5, None), (1.5, 0.5, None), (1.5, 1.5, None)]


def test_bad_sweeps_are_rejected() -> None:
    with pytest.raises(ValueError, match="exactly one"):
        robustness_conditions(attack="random", dynamics="mass")
    with pytest.raises(ValueError, match="field attack: Input should be 'random', 'min_q' or 'action_diff'"):
        robustness_conditions(attack="max_q")
    with pytest.raises(ValueError, match=r"field eps\[0\]: .*greater than or equal to 0"):
        robustness_conditions(attack="random", eps=[-0.1])
    with pytest.raises(ValueError, match=r"field ratios\[0\]: .*greater than 0"):
        robustness_conditions(dynamics="gravity", ratios=[0.0])
    with pytest.raises(ValueError, match="field steps: .*greater than or equal to 1"):
        AttackConfig("min_q", steps=0)
    assert [c.eps for c in robustness_conditions(attack="min_q")] == list(rb.DEFAULT_EPS)


@pytest.mark.parametrize("flags", [[], ["--attack", "min_q", "--dynamics", "mass"]])
def test_cli_needs_exactly_one_perturbation(flags: list[str], tmp_path: Path, capsys: pytest.CaptureFixture,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    from raorl.cli import main

    monkeypatch.setenv("COLUMNS", "200")  # tyro's error box on one row per message
    assert main(["robustness", str(tmp_path), *flags]) == 2
    assert "Error parsing RobustnessArgs: give exactly one of attack or dynamics" in capsys.readouterr().err


def test_cli_options_and_sweep_entries_share_one_grid() -> None:
    """`raorl robustness` and the sweep YAML's robustness entries expose the same perturbation fields."""
    import dataclasses

    from raorl.robustness import RobustnessArgs
    from raorl.sweep import RobustnessSpec

    grid = {f.name for f in dataclasses.fields(RobustnessGrid)}
    assert {"attack", "eps", "dynamics", "ratios", "episodes", "max_episode_steps"} <= grid
    for kind, own in ((RobustnessArgs, {"runs", "out", "workers", "redo"}), (RobustnessSpec, {"datasets", "algorithms", "adversary"})):
        assert {f.name for f in dataclasses.fields(kind)} == grid | own
    args = RobustnessArgs(runs=(Path("r"),), dynamics="friction", ratios=(0.5, 2.0), episodes=3)
    spec = RobustnessSpec(datasets=("d",), dynamics="friction", ratios=(0.5, 2.0), episodes=3)
    assert args.evaluate_kwargs() == spec.evaluate_kwargs() == {
        "dynamics": "friction", "ratios": [0.5, 2.0], "episodes": 3, "seed": 0, "max_episode_steps": None}


# --------------------------------------------------------------------------- results and plots


def _record(run: str, seed: int, condition: Condition, score: float) -> RobustnessRecord:
    return RobustnessRecord(run=run, run_dir=f"runs/{run}", algorithm="rebrac", seed=seed, env_id=ENV,
                            condition=condition, episodes=2, eval_seed=0, max_episode_steps=None,
                            returns=(10.0 * score, 10.0 * score), return_mean=10.0 * score, return_std=0.0,
                            score_mean=score, score_std=1.0)


def test_results_round_trip_into_the_plot(tmp_path: Path) -> None:
    scores = {("raorl", 0): [80.0, 70.0, 50.0], ("raorl", 1): [90.0, 60.0, 40.0],
              ("rebrac", 0): [85.0, 50.0, 20.0], ("rebrac", 1): [75.0, 40.0, 30.0]}
    eps = [0.0, 0.05, 0.1]
    for run in ("raorl", "rebrac"):  # two separate invocations, merged in one plot
        records = [_record(run, s, Condition("min_q", eps=e, attack_order="zero"), scores[run, s][i])
                   for s in (0, 1) for i, e in enumerate(eps)]
        write_results(records, tmp_path / run)
    loaded = load_results([tmp_path / "raorl" / "results.json", tmp_path / "rebrac" / "results.json"])
    assert len(loaded) == 12 and loaded[0] == _record("raorl", 0, Condition("min_q", 0.0, attack_order="zero"), 80.0)

    fig = plot_robustness(loaded, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 0
    lines = {line.get_label(): line for line in fig.axes[0].lines}
    np.testing.assert_array_equal(lines["raorl"].get_xdata(), eps)
    np.testing.assert_allclose(lines["raorl"].get_ydata(), [85.0, 65.0, 45.0])
    np.testing.assert_allclose(lines["rebrac"].get_ydata(), [80.0, 45.0, 25.0])

    with open(tmp_path / "raorl" / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["run"], r["seed"], r["perturbation"], r["attack_order"], float(r["magnitude"]), float(r["score_mean"]))
            for r in rows[:2]] == [("raorl", "0", "min_q", "zero", 0.0, 80.0), ("raorl", "0", "min_q", "zero", 0.05, 70.0)]


def test_mass_friction_heatmap_shows_the_seed_means(tmp_path: Path) -> None:
    records = [_record("raorl", s, Condition("mass_friction", mass_ratio=m, friction_ratio=f), 10 * m + f + s)
               for s in (0, 1) for m in (0.5, 1.5) for f in (0.5, 1.0, 1.5)]
    write_results(records, tmp_path)
    fig = plot_mass_friction_heatmap([tmp_path / "results.json"], tmp_path / "heat.png")
    assert (tmp_path / "heat.png").stat().st_size > 0
    grid = np.asarray(fig.axes[0].images[0].get_array())
    np.testing.assert_allclose(grid, [[5.5 + 0.5, 5.5 + 1.0, 5.5 + 1.5], [15.5 + 0.5, 15.5 + 1.0, 15.5 + 1.5]])


def test_a_bad_results_file_names_the_file_and_the_field(tmp_path: Path) -> None:
    row = _record("raorl", 0, Condition("random"), 1.0).to_row()
    del row["score_mean"]
    path = tmp_path / "results.json"
    path.write_text(json.dumps([row]))
    with pytest.raises(ResultsError, match=r"results\.json\[0\]: field score_mean: required"):
        load_results([path])


def test_restart_computes_only_the_missing_points(agent: Agent, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    sweep = dict(attack="min_q", attack_order="zero", episodes=1, seed=0, max_episode_steps=10, progress=False)
    full = evaluate_robustness([agent], eps=[0.0, 0.05, 0.1], out_dir=tmp_path / "full", **sweep)

    out = tmp_path / "interrupted"
    evaluate_robustness([agent], eps=[0.0, 0.05], out_dir=out, **sweep)
    points = out / "points.jsonl"
    first, _ = points.read_text().splitlines()
    points.write_text(first + "\n" + '{"run": "tin')  # killed while appending the second point

    computed: list[float] = []
    real = rb.evaluate_point
    monkeypatch.setattr(rb.evaluate, "evaluate_point", lambda a, c, *args: computed.append(c.eps) or real(a, c, *args))
    resumed = evaluate_robustness([agent], eps=[0.0, 0.05, 0.1], out_dir=out, **sweep)
    assert computed == [0.05, 0.1]
    assert resumed == full
    assert load_results([out]) == full and len(points.read_text().splitlines()) == 3


def test_redo_recomputes_this_sweeps_points_and_keeps_the_others(agent: Agent, tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "robust"
    common = dict(episodes=1, seed=0, max_episode_steps=10, progress=False, out_dir=out)
    gravity = evaluate_robustness([agent], dynamics="gravity", ratios=[0.5], **common)
    mass = evaluate_robustness([agent], dynamics="mass", ratios=[0.5, 1.5], **common)
    # a stale point: what the mass sweep stored before a change to the evaluation code
    points = out / "points.jsonl"
    stale = [json.loads(line) for line in points.read_text().splitlines()]
    for row in stale:
        row["score_mean"] = -1.0 if row["perturbation"] == "mass" else row["score_mean"]
    points.write_text("".join(json.dumps(row) + "\n" for row in stale))

    computed: list[float] = []
    real = rb.evaluate_point
    monkeypatch.setattr(rb.evaluate, "evaluate_point",
                        lambda a, c, *args: computed.append(c.mass_ratio) or real(a, c, *args))
    assert evaluate_robustness([agent], dynamics="mass", ratios=[0.5, 1.5], **common) != mass  # resumed: stale
    assert computed == []
    redone = evaluate_robustness([agent], dynamics="mass", ratios=[0.5, 1.5], redo=True, **common)
    assert computed == [0.5, 1.5] and redone == mass
    assert sorted(load_results([out]), key=lambda r: r.condition.perturbation) == gravity + mass


def test_points_of_replaced_weights_are_recomputed(agent: Agent, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "robust"
    sweep = dict(dynamics="gravity", ratios=[0.5, 1.5], episodes=1, seed=0, max_episode_steps=10, progress=False,
                 out_dir=out)
    first = evaluate_robustness([dataclasses.replace(agent, weights_id="a")], **sweep)
    assert [r.weights_id for r in first] == ["a", "a"]
    computed: list[float] = []
    real = rb.evaluate_point
    monkeypatch.setattr(rb.evaluate, "evaluate_point",
                        lambda a, c, *args: computed.append(c.gravity_ratio) or real(a, c, *args))
    evaluate_robustness([dataclasses.replace(agent, weights_id="a")], **sweep)
    evaluate_robustness([agent], **sweep)  # weights unknown (None): the points stand
    assert computed == []
    # the run was trained again: same run_dir and seed, other weights
    other = dataclasses.replace(tiny_agent("runs/tiny", 1), seed=agent.seed, weights_id="b")
    again = evaluate_robustness([other], **sweep)
    assert computed == [0.5, 1.5] and [r.weights_id for r in again] == ["b", "b"]
    assert load_results([out]) == again and len((out / "points.jsonl").read_text().splitlines()) == 2


def test_the_weights_digest_sees_values_dtypes_and_not_key_order() -> None:
    from raorl.checkpoint import params_digest

    tree = {"a": np.arange(3, dtype=np.float32), "b": {"c": np.ones((2, 2), np.float16)}}
    assert params_digest(tree) == params_digest({"b": {"c": np.ones((2, 2), np.float16)}, "a": np.arange(3.0).astype(np.float32)})
    assert params_digest(tree) != params_digest({**tree, "a": np.array([0, 1, 3], np.float32)})
    assert params_digest(tree) != params_digest({**tree, "a": np.arange(3, dtype=np.float64)})  # dtype counts


@pytest.mark.slow  # spawning two workers that import jax and MuJoCo takes ~15 s on a busy machine
def test_parallel_workers_match_the_serial_evaluation(tmp_path: Path) -> None:
    agents = [tiny_agent("runs/tiny", 0), tiny_agent("runs/tiny", 1)]
    sweep = dict(dynamics="gravity", ratios=[0.5], episodes=1, seed=0, max_episode_steps=10, progress=False)
    serial = evaluate_robustness(agents, out_dir=tmp_path / "serial", **sweep)
    parallel = evaluate_robustness(agents, out_dir=tmp_path / "parallel", workers=2, loader=tiny_agent, **sweep)
    assert parallel == serial
    with pytest.raises(ValueError, match="loader"):
        evaluate_robustness(agents, out_dir=tmp_path / "x", workers=2, **sweep)


@pytest.mark.slow  # trains a tiny run first
def test_cli_evaluates_a_trained_run(hopper_hdf5: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from raorl.cli import main
    from raorl.train import TrainConfig, train

    run = train(TrainConfig(dataset=str(hopper_hdf5), out=tmp_path / "run", steps=4, eval_every=4, eval_episodes=1,
                            batch_size=16, seeds=2, set=("hidden_dims=[16,16]",)), progress=False).run_dir
    agents = rb.load_agents(run)
    assert [a.seed for a in agents] == [0, 1] and agents[0].env_id == ENV
    assert agents[0].weights_id != agents[1].weights_id
    assert [a.weights_id for a in rb.load_agents(run)] == [a.weights_id for a in agents]  # the files decide it
    out = tmp_path / "robust"
    rc = main(["robustness", str(run), "--attack", "min_q", "--eps", "0", "0.05", "--episodes", "1",
               "--out", str(out)])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "normalised score" in printed and str(out / "robustness.png") in printed
    assert "over 2 seeds" in printed and "(one seed)" not in printed
    records = load_results([out])
    assert sorted((r.seed, r.condition.eps) for r in records) == [(0, 0.0), (0, 0.05), (1, 0.0), (1, 0.05)]
    assert {(r.seed, r.weights_id) for r in records} == {(a.seed, a.weights_id) for a in agents}
    # eps = 0 is the run's own clean evaluation
    clean = run_episodes(partial(gym.make, ENV), jax.jit(agents[1].act), 1, 0).returns
    assert [r.returns for r in records if (r.seed, r.condition.eps) == (1, 0.0)] == [tuple(clean)]


@pytest.mark.parametrize("kwargs", [
    {"perturbation": "mass", "mass_ratio": 0.5, "friction_ratio": 2.0},   # would scale friction too
    {"perturbation": "friction", "eps": 0.1},
    {"perturbation": "min_q", "eps": 0.1, "gravity_ratio": 0.9},
    {"perturbation": "random", "eps": 0.1, "attack_order": "first"},
    {"perturbation": "min_q", "eps": 0.1, "attack_order": "zero", "attack_steps": 3},
])
def test_a_condition_refuses_fields_its_perturbation_does_not_use(kwargs: dict) -> None:
    with pytest.raises(ValueError, match=kwargs["perturbation"]):
        Condition(**kwargs)


def test_a_first_order_condition_without_steps_means_the_default() -> None:
    condition = Condition("min_q", eps=0.1, attack_order="first")
    assert condition.attack().steps == DEFAULT_ATTACK_STEPS
    assert condition.label == Condition("min_q", eps=0.1, attack_order="first", attack_steps=10).label


@pytest.mark.parametrize("grid", [{"attack": "random", "eps": (0.05, 0.05)},
                                  {"dynamics": "mass", "ratios": (1.0, 0.5, 1.0)}])
def test_a_grid_with_a_repeated_value_is_refused(grid: dict) -> None:
    with pytest.raises(ValueError, match="repeats a value"):
        RobustnessGrid(**grid)


def test_a_rorl_run_is_attacked_like_the_others(hopper_hdf5: Path, tmp_path: Path) -> None:
    from raorl.algos import sac_n
    from raorl.data import load as load_dataset
    from raorl.runs.load import load_run
    from raorl.train import TrainConfig, train

    run = train(TrainConfig(dataset=str(hopper_hdf5), algo="rorl", out=tmp_path / "run", steps=4, eval_every=4,
                            eval_episodes=1, batch_size=16, set=("hidden_dims=[16,16]", "num_critics=3",
                                                                 "num_samples=2")), progress=False).run_dir
    (agent,) = rb.load_agents(run)
    assert agent.algo == "rorl" and agent.q is not None
    loaded = load_run(run)
    obs = np.asarray(load_dataset(hopper_hdf5).observations[:5])
    action = np.asarray(agent.act(obs))
    # the min-Q attack reads the ensemble's mean, as RORL's attacker does
    critic = sac_n.networks(loaded.state(0).act_dim, loaded.acfg)[1]
    state = loaded.state(0)
    q_all = critic.apply(state.critic, (obs - state.obs_mean) / state.obs_std, action)
    np.testing.assert_allclose(agent.q(obs, action), q_all.mean(0), rtol=1e-5)
    assert q_all.shape == (3, 5)
    records = evaluate_robustness([agent], out_dir=tmp_path / "robust", attack="min_q", eps=[0.0, 0.1],
                                  episodes=1, seed=0)
    assert sorted(r.condition.eps for r in records) == [0.0, 0.1]
    records = evaluate_robustness([agent], out_dir=tmp_path / "mass", dynamics="mass", ratios=[0.5], episodes=1, seed=0)
    assert len(records) == 1 and np.isfinite(records[0].returns).all()
