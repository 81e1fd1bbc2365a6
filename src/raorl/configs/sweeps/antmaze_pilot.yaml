# AntMaze medium and large: the budget pilot, and the rules of the study it budgets (issue 42). Written and
# committed before any trial of it ran; nothing below changes once a trial has run.
#   raorl data build raorl/antmaze/medium-play-v0 && raorl data build raorl/antmaze/large-play-v0
#   raorl sweep antmaze_pilot --backend local --out results/antmaze_pilot --only NAME --until B
#   raorl report results/antmaze_pilot --budgets 200000 300000 400000   (its "Budget pilot" section applies the rule)
#
# Settings, the same in the pilot and the study: ReBRAC with CORL's AntMaze values as configs/rebrac/antmaze.yaml
# holds them (batch 256, actor lr 3e-4, critic lr 5e-5, gamma 0.999, rewards x 100, raw states, the level's
# actor_bc / critic_bc), taken as they are (`profile: d4rl-1m`); RAORL = the same plus the relaxed state adversary at
# the paper's (eps, alpha) = (0.05, 0.9) of the data's mean |s' - s| (configs/adversary/antmaze.yaml). Evaluation
# during training every 25k updates on 50 episodes of D4RL's evaluation task (start and goal fixed per maze).
#
# The pilot (this file's trials): tuning seeds 100 and 101, never reporting seeds, ReBRAC on medium-play and
# large-play, trained in stages with `--until` 200k, 300k, 400k (a resumed stage is the uninterrupted run).
# Rule: a maze size's budget B is the smallest of 200k, 300k, 400k at which BOTH tuning seeds' means of their 3
# evaluations up to B (at B - 50k, B - 25k, B) are above the data's evaluation-goal success (the data's level:
# 6.2% of medium-play's episodes reach the evaluation goal; large-play's, from `raorl data info`, is in the report).
# A size's pilot runs stop once its B is fixed. If ReBRAC has not got there by 400k on a size, RAORL's two tuning
# seeds (the second grid) run there to 400k: if RAORL gets there, that size is trained at 400k with both methods
# (the claim becomes "RAORL learns where ReBRAC does not"); if neither does, the size is reported as not learned,
# with both curves, and left out of the claims. The pilot's curves and each B are committed before the first
# reporting trial; a diverse maze (medium-diverse, large-diverse) takes the B of its play maze's size.
#
# The study (a spec of its own, antmaze_medium_large, written once B is fixed, with these rules):
#   - reporting seeds 0-4, one seed per trial, critics kept (the min-Q attack needs them), and a final evaluation
#     of the last checkpoint on 100 episodes (CORL's count, `final_episodes: 100`): that is a seed's score; the
#     mean of the last 3 training evaluations is reported beside it;
#   - order: medium-play and large-play with both methods (20 trials); umaze-diverse seeds 3 and 4 of ReBRAC and
#     RAORL on antmaze_cpu's own config (200k updates, evaluation every 20k on 20 episodes; so that cell has 5
#     seeds); RAORL at 0.03 x state std, alpha 0.9, on medium-play and large-play (10 trials); then medium-diverse
#     and large-diverse with both methods: 5 seeds each if the ceiling below leaves room for all 20 trials at the
#     pilot's measured trial times, else the most seeds (the same for every cell, at least 3) that fit, else none;
#   - robustness on every maze where both methods learned (ReBRAC and RAORL above the data's level on the
#     100-episode finals, the learned-table's rule): min-Q (first order) and random observation attacks at eps 0,
#     0.025, 0.05, 0.075, 0.1 x state std, body mass and friction at 0.5-1.5 x nominal, 20 episodes a point, every
#     reporting seed;
#   - claims: "RAORL >= ReBRAC" per maze and over the mazes, rliable P(improve) with its stratified-bootstrap 95%
#     interval, held / did not hold / inconclusive, no verdict under 3 seeds, judged on the 100-episode finals.
#
# Budget (stated before the runs; process-hours of one single-threaded process on one core, the other busy), from
# benchmarks/antmaze_trial_split.py on medium-play (AMD EPYC family 26 model 2, AVX-512, 2026-12-24): a 25k interval
# of ReBRAC costs 233 s (updates 92%, a 50-episode evaluation 8%, checkpoints under 0.1%), RAORL ~1.4x (the
# adversary's cost on MuJoCo, docs/performance.md):
#   pilot: 4 ReBRAC runs x 200k = 2.1 h if every B is 200k; at most 4 x 400k ReBRAC + 4 x 400k RAORL = 9.9 h;
#   study at B = 200k: play mazes 10 ReBRAC + 10 RAORL trials 12.8 h, umaze-diverse 4 trials 3.3 h, RAORL at
#   0.03 x std 10 trials 7.5 h, robustness 20 trials x ~6 min 2.0 h, diverse mazes 20 trials 12.8 h; finals
#   (100 episodes, up to 1000 steps each: ~40 s a trial) 0.7 h: about 41 h with a 200k pilot, ~49 h at most;
#   ceiling for items 3-6 of issue 42 together: 60 process-hours. Stated against spent in the report's Compute
#   section when the study ends.
name: antmaze_pilot
steps: 400000
seeds: 2
seed: 100
seeds_per_trial: 1
batch_size: null     # CORL's 256, from configs/
eval_every: 25000
eval_episodes: 50
profile: d4rl-1m
grids:
  - datasets: &play [raorl/antmaze/medium-play-v0, raorl/antmaze/large-play-v0]
    algorithms: [rebrac]
    adversary: [false]
  # only on a size where ReBRAC has not fixed B by 400k (the rule above)
  - datasets: *play
    algorithms: [rebrac]
    adversary: [true]
