# Adroit pen: the budget pilot, and the rules of the study it budgets (issue 44). Written and committed before any
# trial of it ran (and before its datasets exist); nothing below changes once a trial has run.
#   raorl behaviour train pen ...   (the behaviour policy: docs/datasets.md)
#   raorl data build raorl/pen/expert-v0 && raorl data build raorl/pen/cloned-v0
#   raorl sweep pen_pilot --backend local --out results/pen_pilot --only NAME --until B
#   raorl report results/pen_pilot --budgets 50000 100000 200000   (its "Budget pilot" section applies the rule)
#
# Settings, the same in the pilot and the study: ReBRAC with CORL's pen values as configs/rebrac/pen.yaml holds them
# (batch 256, learning rates 3e-4, raw states; actor_bc / critic_bc 0.01 / 0.01 on expert, 0.05 / 0.5 on cloned),
# taken as they are (`profile: d4rl-1m`); RAORL = the same plus the relaxed state adversary at the paper's pen
# (eps, alpha) of the data's mean |s' - s| (configs/adversary/pen.yaml: expert (0.03, 0.9), cloned (0.01, 0.8)).
# Evaluation during training every 10k updates on 50 episodes of D4RL's pen task (raorl/pen-v1).
#
# The pilot (this file's trials): tuning seed 100 of ReBRAC on each dataset, trained in stages with `--until` 50k,
# 100k, 200k (a resumed stage is the uninterrupted run). Rule: a dataset's budget B is the smallest of 50k, 100k,
# 200k at which the seed's mean of its last 3 evaluations (at B - 20k, B - 10k, B) is at the data's level or above
# (the data's own normalised mean return; D4RL's pen scale, 100 = DAPG's expert). The report's section tests
# "above"; a mean exactly at the level (improbable for 50-episode means) counts as reached. A dataset's pilot run stops once its
# B is fixed; if 200k does not get there, B = 200k and the report says ReBRAC did not reach the data's level.
#
# The study (a spec of its own, pen_cpu, written once both B are fixed, with these rules):
#   - reporting seeds 0-4 of ReBRAC and RAORL on both datasets at their B (20 trials), one seed per trial, critics
#     kept (the min-Q attack needs them), a final evaluation of the last checkpoint on 100 episodes
#     (`final_episodes: 100`): that is a seed's score; the mean of its last 3 training evaluations beside it;
#   - robustness on every dataset where both methods learned (their 100-episode finals above the data's level by the
#     learned-table's rule): min-Q (first order) and random observation attacks at eps 0, 0.025, 0.05, 0.075, 0.1 x
#     state std, body mass and friction at 0.5-1.5 x nominal, 20 episodes a point, every reporting seed;
#   - claims: "RAORL >= ReBRAC" per dataset and pooled, rliable P(improve) with its stratified-bootstrap 95% interval,
#     held / did not hold / inconclusive, judged on the 100-episode finals.
#
# Budget (stated before the runs; process-hours of one single-threaded process on one core, the other busy), for
# issue 44's items 1-5 together, ceiling 20 h:
#   behaviour policy: 3M SAC steps at the 125-160 steps/s measured (AMD EPYC family 26 model 2, AVX-512,
#   2026-12-24, the other core busy) = 5.5-6.7 h;
#   datasets: 2 x 500k rollout steps and 20k cloning updates, ~0.3 h;
#   pilot: 2 ReBRAC runs of at most 200k updates at ~100 updates/s (AntMaze's measured rate, similar network sizes)
#   plus 50-episode evaluations of 100-step episodes every 10k = at most 1.2 h;
#   study: 10 ReBRAC + 10 RAORL trials (RAORL ~1.4x) at B: 6.7 h at B = 100k on both, 13.4 h at 200k;
#   robustness: 32 points x 20 episodes of 100 steps per seed, ~0.5 h for 20 trials.
#   Total: ~15 h at B = 100k; at B = 200k on both datasets ~22 h, over the ceiling: then the expert dataset (where
#   the paper's two methods tie: 154.9 vs 154.1) runs seeds 0-2 of both methods and cloned keeps seeds 0-4
#   (~19 h). Stated against spent in the report's Compute section when the study ends.
name: pen_pilot
steps: 200000
seeds: 1
seed: 100
seeds_per_trial: 1
batch_size: null     # CORL's 256, from configs/
eval_every: 10000
eval_episodes: 50
profile: d4rl-1m
grids:
  - datasets: [raorl/pen/expert-v0, raorl/pen/cloned-v0]
    algorithms: [rebrac]
    adversary: [false]
