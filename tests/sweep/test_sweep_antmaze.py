"""configs/sweeps/antmaze_cpu.yaml: loads, expands to its 22 trials (umaze-diverse's ReBRAC and RAORL at 5 seeds), resolves CORL's AntMaze values, and gives
the robustness evaluations to umaze's ReBRAC and RAORL trials only, without changing what they train."""

from __future__ import annotations

from raorl.data.spec import parse
from raorl.sweep import expand_grid, load_sweep_spec
from raorl.train import algo_config


def test_antmaze_cpu_spec() -> None:
    spec = load_sweep_spec("antmaze_cpu")
    assert (spec.train.steps, spec.train.seeds, spec.seeds_per_trial, spec.train.profile) == (200_000, 3, 1, "d4rl-1m")
    trials = {t.name: t for t in expand_grid(spec)}
    assert len(trials) == 22  # 2 datasets x (RAORL, ReBRAC, IQL) x 3 seeds, and seeds 3-4 of umaze-diverse's ReBRACs
    added = {n for n in trials if n.endswith(("__s3", "__s4"))}
    assert added == {f"antmaze-umaze-diverse-v0__rebrac__{arm}__s{s}" for arm in ("raorl", "base") for s in (3, 4)}
    assert trials["antmaze-umaze-diverse-v0__rebrac__base__s4"].train.steps == 200_000
    assert {parse(t.train.dataset).env_id for t in trials.values()} == {"raorl/antmaze-umaze-v2"}
    diverse = parse("raorl/antmaze/umaze-diverse-v0")
    raorl = algo_config(trials["antmaze-umaze-diverse-v0__rebrac__raorl__s2"].train, diverse)
    assert raorl.adversary.enabled and (raorl.adversary.eps_scale, raorl.adversary.alpha) == (0.05, 0.9)
    assert (raorl.batch_size, raorl.gamma, raorl.reward_scale, raorl.critic_lr) == (256, 0.999, 100.0, 5e-5)
    assert (raorl.actor_bc, raorl.critic_bc) == (0.003, 0.001)
    base = algo_config(trials["antmaze-umaze-v0__rebrac__base__s0"].train, parse("raorl/antmaze/umaze-v0"))
    assert not base.adversary.enabled and (base.actor_bc, base.critic_bc) == (0.003, 0.002)
    iql = algo_config(trials["antmaze-umaze-v0__iql__base__s1"].train, parse("raorl/antmaze/umaze-v0"))
    assert (iql.expectile, iql.temperature, iql.reward_bias, iql.reward_scale) == (0.9, 10.0, -1.0, 1.0)
    assert iql.batch_size == 256


def test_antmaze_cpu_robustness_covers_umaze_rebrac_only() -> None:
    trials = expand_grid(load_sweep_spec("antmaze_cpu"))
    covered = {t.name: sorted(r.attack or r.dynamics for r in t.robustness) for t in trials if t.robustness}
    assert covered == {f"antmaze-umaze-v0__rebrac__{arm}__s{s}": ["friction", "mass", "random"]
                       for arm in ("raorl", "base") for s in range(3)}
    # no min_q attack, so no trial is asked to keep its critic: the finished trials' training stands
    assert not any(t.train.save_critic for t in trials)
    random = next(r for t in trials for r in t.robustness if r.attack == "random")
    assert (random.eps, random.episodes) == ((0.0, 0.025, 0.05, 0.075, 0.1), 20)


def test_antmaze_medium_large_spec_trains_at_the_pilots_budget() -> None:
    spec = load_sweep_spec("antmaze_medium_large")
    shared = (spec.final_episodes, spec.save_critics, spec.train.eval_every, spec.train.eval_episodes)
    assert shared == (100, "all", 25_000, 50)
    trials = {t.name: t for t in expand_grid(spec)}
    assert len(trials) == 30  # medium-play and large-play: ReBRAC, RAORL and RAORL at 0.03 x std, seeds 0-4
    assert {t.train.steps for t in trials.values()} == {300_000}  # both play mazes' B from the pilot
    assert {parse(t.train.dataset).env_id for t in trials.values()} == {"raorl/antmaze-medium-v2",
                                                                         "raorl/antmaze-large-v2"}
    assert all(t.train.save_critic for t in trials.values())
    medium = parse("raorl/antmaze/medium-play-v0")
    paper = algo_config(trials["antmaze-medium-play-v0__rebrac__raorl__s4"].train, medium)
    assert (paper.adversary.eps_scale, paper.adversary.alpha) == (0.05, 0.9)
    assert paper.adversary.radius_unit == "state_change"
    std = algo_config(trials["antmaze-medium-play-v0__rebrac__raorl_eps0.03std_alpha0.9__s0"].train, medium)
    assert (std.adversary.eps_scale, std.adversary.alpha, std.adversary.radius_unit) == (0.03, 0.9, "state_std")
    # the pilot's seeds (100, 101) are tuning seeds: no reporting trial uses them
    assert {int(name.rsplit("__s", 1)[1]) for name in trials} == set(range(5))


def test_pen_cpu_spec_trains_at_the_pilots_budget() -> None:
    spec = load_sweep_spec("pen_cpu")
    shared = (spec.final_episodes, spec.save_critics, spec.train.eval_every, spec.train.eval_episodes)
    assert shared == (100, "all", 10_000, 50)
    trials = {t.name: t for t in expand_grid(spec)}
    assert len(trials) == 20  # expert and cloned, ReBRAC and RAORL, seeds 0-4
    assert {t.train.steps for t in trials.values()} == {50_000}  # both datasets' B from the pilot
    cloned = algo_config(trials["pen-cloned-v0__rebrac__raorl__s3"].train, parse("raorl/pen/cloned-v0"))
    assert (cloned.adversary.eps_scale, cloned.adversary.alpha) == (0.01, 0.8)  # the paper's pen-cloned values
    expert = algo_config(trials["pen-expert-v0__rebrac__raorl__s0"].train, parse("raorl/pen/expert-v0"))
    assert (expert.adversary.eps_scale, expert.adversary.alpha) == (0.03, 0.9)
    base = algo_config(trials["pen-expert-v0__rebrac__base__s0"].train, parse("raorl/pen/expert-v0"))
    assert not base.adversary.enabled


def test_pen_cpu_robustness_covers_every_trial_of_the_datasets_where_both_learned() -> None:
    trials = expand_grid(load_sweep_spec("pen_cpu"))
    covered = {t.name: sorted(r.attack or r.dynamics for r in t.robustness) for t in trials if t.robustness}
    assert covered == {f"pen-{level}-v0__rebrac__{arm}__s{s}": ["friction", "mass", "min_q", "random"]
                       for level in ("expert", "cloned") for arm in ("raorl", "base") for s in range(5)}
    min_q = next(r for t in trials for r in t.robustness if r.attack == "min_q")
    assert (min_q.eps, min_q.episodes, min_q.attack_order) == ((0.0, 0.025, 0.05, 0.075, 0.1), 20, "first")
    mass = next(r for t in trials for r in t.robustness if r.dynamics == "mass")
    assert (mass.ratios[0], mass.ratios[-1], len(mass.ratios), mass.episodes) == (0.5, 1.5, 11, 20)
