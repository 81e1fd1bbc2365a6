# AntMaze medium and large: ReBRAC against RAORL where the paper says RAORL gains most (issue 42), the reporting
# trials. Its rules are the header of configs/sweeps/antmaze_pilot.yaml, committed before the pilot's first trial;
# this file adds the budgets the pilot fixed and nothing else. Written and committed before its first trial.
#   raorl data build raorl/antmaze/medium-play-v0 && raorl data build raorl/antmaze/large-play-v0
#   raorl sweep antmaze_medium_large --backend local --out results/antmaze_medium_large --only NAME
#   raorl report results/antmaze_medium_large
#
# Budgets from the pilot (`raorl report results/antmaze_pilot --budgets 200000 300000 400000`, committed with its
# curves before this file):
#   medium-play: B = 300,000 (ReBRAC's tuning seeds 100 and 101: means of their evaluations at 250k, 275k, 300k
#   14.7 and 8.7 against the data's 6.2; at 200k seed 100's was 2.7, below it);
#   large-play: B = 300,000 (seeds 100 and 101: means at 250k-300k 52.0 and 36.7 against the data's 16.9; at 200k
#   seed 101's was 12.0, below it); its grids were appended below once the pilot fixed it, before any of them ran;
#   medium-diverse and large-diverse take their play maze's B (the pilot's rule).
#
# Order (the pilot header's): medium-play and large-play with both methods, seeds 0-4 (20 trials); umaze-diverse
# seeds 3 and 4 of ReBRAC and RAORL on antmaze_cpu's own config (`raorl sweep antmaze_cpu` with its seeds raised
# to 5, `--only` those four trials, into results/antmaze_cpu); RAORL at 0.03 x state std, alpha 0.9, on medium-play
# and large-play (10 trials); then the diverse mazes (their grids appended when they start, with the seed count
# below). Trials of a maze without its B run no earlier than the grid that gives it.
#
# Every trial: one seed, CORL's AntMaze settings (configs/rebrac/antmaze.yaml, `profile: d4rl-1m`), RAORL the
# same plus the adversary at (eps, alpha) = (0.05, 0.9) of the data's mean |s' - s| (configs/adversary/antmaze.yaml),
# evaluation every 25k updates on 50 episodes of D4RL's evaluation task, critics kept (`save_critics: all`: the
# min-Q attack needs them), a final evaluation of the last checkpoint on 100 episodes (`final_episodes: 100`):
# a seed's score; the report shows the mean of its last 3 training evaluations beside it.
#
# Robustness entries are appended once a maze's 10 trials of both methods are DONE and before any robustness
# point is computed, only where both methods learned (their 100-episode finals above the data's level by the
# learned-table's rule): min-Q (first order) and random attacks at eps 0, 0.025, 0.05, 0.075, 0.1 x state std,
# body mass and friction at 0.5-1.5 x nominal, 20 episodes a point, every reporting seed.
#
# Budget, stated before the runs (process-hours of one single-threaded process on one core, the other core
# busy; AMD EPYC family 26 model 2, AVX-512), from the pilot's measured times: a 25k ReBRAC interval on
# medium-play took a median 283 s (results/antmaze_pilot, metrics.jsonl wall_s; the 233 s of
# benchmarks/antmaze_trial_split.py without test runs beside it), so a ReBRAC trial is 0.95 h at 300k, 0.63 h at
# 200k, 1.27 h at 400k; RAORL 1.3x (antmaze_cpu's measured 81.5 vs 63.7 min per trial); a final evaluation
# ~40 s; robustness ~0.15 h per trial (32 points of 20 episodes).
#   spent by the pilot so far: 2.6 h (medium-play to 300k, large-play seed 100 to 100k); large-play to its B:
#   +1.3 h at 200k, +2.6 h at 300k, +7.2 h at 400k with RAORL's tuning seeds;
#   medium-play 5 ReBRAC + 5 RAORL at 300k: 11.0 h; large-play the same at B: 7.3 h (200k), 11.0 h (300k),
#   14.6 h (400k); umaze-diverse's 4 trials at 200k: 4.8 h; RAORL at 0.03 x std: 6.2 h on medium-play plus 4.1 /
#   6.2 / 8.3 h on large-play; robustness on the two play mazes: 3.0 h;
#   diverse mazes, 5 seeds of both methods on both: 18.3 / 22.0 / 25.6 h, plus robustness 3.0 h.
#   Total at large-play B = 200k: 61.5 h with 5 diverse seeds; ceiling 60 h for items 3-6 of issue 42 together.
#   So the diverse mazes get n seeds, n the largest of 5, 4, 3 with (hours spent when they start) +
#   n / 5 x (their estimate above at the B's fixed, robustness included) <= 60, else none: 4 at B = 200k, 3 or none
#   beyond. Stated against spent in the report's Compute section and the closing note when the study ends.
#   With both B = 300k (the pilot spent 4.2 h: 0.92-1.31 h per 300k ReBRAC trial, 41-128 updates/s): pilot 4.2 +
#   play mazes 22.0 + umaze-diverse 4.8 + RAORL at 0.03 x std 12.4 + robustness 3.0 = 46.4 h before the diverse
#   mazes, which cost 5.0 h a seed (22.0 + 3.0 for 5): 13.6 h left under the ceiling is 2 seeds, under 3, so at these
#   estimates the diverse mazes run none; the rule is applied with the hours actually spent when their turn comes.
name: antmaze_medium_large
steps: 300000
seeds: 5
seed: 0
seeds_per_trial: 1
batch_size: null     # CORL's 256, from configs/
eval_every: 25000
eval_episodes: 50
profile: d4rl-1m
save_critics: all
final_episodes: 100
grids:
  # medium-play at its B, ReBRAC and RAORL at the paper's (0.05, 0.9)
  - datasets: &medium_play [raorl/antmaze/medium-play-v0]
    algorithms: [rebrac]
    adversary: [false, true]
    steps: 300000
  # RAORL at 0.03 x state std, alpha 0.9 (runs after the play mazes' 20 trials and umaze-diverse's 4)
  - datasets: *medium_play
    algorithms: [rebrac]
    adversary: [true]
    eps: [0.03]
    eps_unit: state_std
    alpha: [0.9]
    steps: 300000
  # large-play at its B (appended once the pilot fixed it, before any of these ran)
  - datasets: &large_play [raorl/antmaze/large-play-v0]
    algorithms: [rebrac]
    adversary: [false, true]
    steps: 300000
  - datasets: *large_play
    algorithms: [rebrac]
    adversary: [true]
    eps: [0.03]
    eps_unit: state_std
    alpha: [0.9]
    steps: 300000
# Robustness (the header's rule): a maze's entries are added once its 10 trials of both methods are DONE and both
# methods' 100-episode finals lie above the data's level (mean's 95% interval above it; `raorl report
# results/antmaze_medium_large`), and before any robustness point is computed. `raorl sweep antmaze_medium_large`
# again runs these on the finished trials.
#   large-play (added 2026-12-25): ReBRAC 47.6 [39.0, 57.6], RAORL 39.2 [18.6, 54.0] against the data's 16.9
#   (5 seeds each). The entries also match the RAORL arm at 0.03 x state std once its trials are DONE.
#   medium-play: not added, ReBRAC 11.4 [4.4, 18.8] and RAORL 10.0 [6.0, 14.2] do not lie above the data's 6.2.
robustness:
  - datasets: &robust [raorl/antmaze/large-play-v0]
    algorithms: [rebrac]
    adversary: [true, false]
    attack: min_q
    eps: &radii [0.0, 0.025, 0.05, 0.075, 0.1]
    episodes: 20
  - datasets: *robust
    algorithms: [rebrac]
    adversary: [true, false]
    attack: random
    eps: *radii
    episodes: 20
  - datasets: *robust
    algorithms: [rebrac]
    adversary: [true, false]
    dynamics: mass
    ratios: &ratios [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
    episodes: 20
  - datasets: *robust
    algorithms: [rebrac]
    adversary: [true, false]
    dynamics: friction
    ratios: *ratios
    episodes: 20
