# Adroit pen: ReBRAC against RAORL on the locally built pen-expert and pen-cloned (issue 44), the reporting trials.
# Its rules are the header of configs/sweeps/pen_pilot.yaml, committed before the pilot's first trial; this file adds
# the budgets the pilot fixed and nothing else. Written and committed before its first trial.
#   raorl data build raorl/pen/expert-v0 && raorl data build raorl/pen/cloned-v0
#   raorl sweep pen_cpu --backend local --out results/pen_cpu --only NAME
#   raorl report results/pen_cpu
#
# Budgets from the pilot (`raorl report results/pen_pilot --budgets 50000 100000 200000`, committed with its curves
# before this file), ReBRAC's tuning seed 100, mean of its evaluations at 30k, 40k, 50k (50 episodes each):
#   expert: B = 50,000 (93.0 against the data's 91.9);
#   cloned: B = 50,000 (76.2 against the data's 45.8).
#
# Every trial: reporting seeds 0-4, one seed per trial, ReBRAC with CORL's pen settings (configs/rebrac/pen.yaml,
# `profile: d4rl-1m`), RAORL the same plus the adversary at the paper's pen (eps, alpha) of the data's mean
# |s' - s| (configs/adversary/pen.yaml: expert (0.03, 0.9), cloned (0.01, 0.8)), evaluation every 10k updates on 50
# episodes of D4RL's pen task, critics kept (`save_critics: all`: the min-Q attack needs them), a final evaluation of
# the last checkpoint on 100 episodes (`final_episodes: 100`): a seed's score; the report shows the mean of its last 3
# training evaluations beside it.
#
# Robustness entries are appended once a dataset's 10 trials are DONE and before any robustness point is computed,
# only where both methods learned (their 100-episode finals above the data's level by the learned-table's rule):
# min-Q (first order) and random attacks at eps 0, 0.025, 0.05, 0.075, 0.1 x state std, body mass and friction at
# 0.5-1.5 x nominal, 20 episodes a point, every reporting seed.
#
# Budget, stated before the runs (process-hours of one single-threaded process on one core, the other core busy;
# AMD EPYC family 26 model 2, AVX-512), from the pilot's measured times: a 10k ReBRAC interval took 91-120 s
# (results/pen_pilot, metrics.jsonl wall_s), so a ReBRAC trial at 50k is ~0.14 h, RAORL ~0.18 h (1.3x, as on
# AntMaze); 20 trials ~3.2 h, finals included (100 episodes of 100 steps, under a minute); robustness ~0.05 h a
# trial (32 points of 20 episodes of up to 100 steps), ~1.0 h for 20. Spent before them on issue 44's items 1-5:
# ~4.6 h behaviour policy, ~0.3 h datasets and selection, ~0.3 h pilot. Total ~9.4 h of the 20 h ceiling.
name: pen_cpu
steps: 50000
seeds: 5
seed: 0
seeds_per_trial: 1
batch_size: null     # CORL's 256, from configs/
eval_every: 10000
eval_episodes: 50
profile: d4rl-1m
save_critics: all
final_episodes: 100
grids:
  - datasets: [raorl/pen/expert-v0, raorl/pen/cloned-v0]
    algorithms: [rebrac]
    adversary: [false, true]
    steps: 50000
# Robustness (the header's rule): each dataset's entries were added once its 10 trials were DONE and both methods'
# 100-episode finals lay above the data's level (mean's 95% interval above it; `raorl report results/pen_cpu`), and
# before any robustness point was computed. `raorl sweep pen_cpu` again runs only these on the finished trials.
#   expert (added 2026-12-25): ReBRAC 107.1 [99.3, 112.5], RAORL 105.8 [100.4, 110.9] against the data's 91.9 (5 seeds each).
#   cloned (added 2026-12-25): ReBRAC 86.5 [79.8, 92.5], RAORL 85.5 [77.0, 93.4] against the data's 45.8 (5 seeds each).
robustness:
  - datasets: &pen [raorl/pen/expert-v0, raorl/pen/cloned-v0]
    algorithms: [rebrac]
    adversary: [true, false]
    attack: min_q
    eps: &radii [0.0, 0.025, 0.05, 0.075, 0.1]
    episodes: 20
  - datasets: *pen
    algorithms: [rebrac]
    adversary: [true, false]
    attack: random
    eps: *radii
    episodes: 20
  - datasets: *pen
    algorithms: [rebrac]
    adversary: [true, false]
    dynamics: mass
    ratios: &ratios [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
    episodes: 20
  - datasets: *pen
    algorithms: [rebrac]
    adversary: [true, false]
    dynamics: friction
    ratios: *ratios
    episodes: 20
