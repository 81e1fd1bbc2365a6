# RORL-2 at a CPU budget, for Table 2 (right) beside RAORL and ReBRAC:
# `raorl sweep rorl_cpu --out results/rorl_cpu`, then `raorl report results/rorl_cpu`. Rules and budget below
# were written and committed before the first trial ran.
#
# Cost (benchmarks/throughput.py, 2026-12-21, docs/performance.md): a RORL-2 update at batch 256 with RORL's
# published settings (20 perturbed copies of every state in each of its three terms) is 23 GFLOP, 26x ReBRAC's;
# 0.9 updates/s on one thread of the 2-core AMD EPYC with its core shared, which is ~1.5/s on a core of its own
# with the other busy (ReBRAC ran 27.5/s there against 46-51/s pinned). RORL-10 is 4x RORL-2 (0.2/s shared).
#
# Budget (at most ~8 core-hours): RORL-2 on raorl/hopper/medium-expert-v0, 3 seeds (0-2), 10,000 updates of
# batch 256 each (~1.9 h a seed at 1.5/s), evaluated every 2,500 updates with 10 episodes; the min-Q robustness
# sweep (first order, 10 steps; eps 0, 0.025, 0.05, 0.075, 0.1 x state std; 20 episodes a point) on every seed,
# ~0.3 h each: about 6.6 core-hours. RORL-10 does not fit (10,000 updates are 8-14 h a seed): it runs at its own
# budget with `RORL=1 benchmarks/paper_budget.sh` on a GPU. RORL's published budget is 3M updates; 10,000 is
# 0.3% of it, so the run answers whether RORL-2 learns at all at a CPU budget, and what the attack does to it.
#
# Rules:
# * hyperparameters: RORL's published benchmark settings for hopper-medium-expert (configs/rorl/hopper.yaml,
#   `profile: d4rl-1m`, its top level), 2 critics, Q-smoothing pairing as RORL's code; no relaxed adversary;
# * "did it learn": the mean over the 3 seeds of the final evaluation is at least the data's level (config.json's
#   data.level); if not, the docs say RORL-2 did not learn at this budget and its robustness numbers are shown
#   as those of a policy that has not learned, judged for nothing;
# * Table 2 (right): `raorl report` of this folder, with the radius study's hopper ReBRAC and RAORL trials
#   (100k updates, seeds 0-4, 20-episode min-Q sweeps) copied in unchanged once they are done, so the budget
#   line shows the different budgets; the paper's RAORL, RORL-10 and RORL-2 columns beside them.
name: rorl_cpu
steps: 10000
batch_size: 256
seeds: 3
seed: 0
seeds_per_trial: 1
eval_every: 2500
eval_episodes: 10
profile: d4rl-1m   # RORL's published values (the top level of configs/rorl/)
grids:
  - datasets: [raorl/hopper/medium-expert-v0]
    algorithms: [rorl]
    adversary: [false]
    set: [num_critics=2]
    tag: n2
robustness:
  - datasets: [raorl/hopper/medium-expert-v0]
    algorithms: [rorl]
    adversary: [false]
    attack: min_q
    eps: [0.0, 0.025, 0.05, 0.075, 0.1]
    episodes: 20
