# Where does the relaxed adversary pay? RAORL's training radius swept against the robustness it buys, on
# ReBRAC policies that have learned: `raorl sweep radius_study --out results/radius_study`, then
# `raorl report results/radius_study`. Rules below were written and committed before the first trial ran.
#
# Why: at the paper's radius (eps_scale 0.05 of the mean |s'-s| per dimension) the training ball is about
# 0.004 state std wide on hopper and walker2d (mean |s'-s| is ~0.08 / ~0.07 std there, 0.9 on halfcheetah),
# while the min-Q attack it is judged against reaches 0.025-0.1 std. Here the radius is also set in state std
# units (eps_unit: state_std, the unit `raorl robustness` attacks in).
#
# Trials (ReBRAC base, cpu-60k profile via `profile: auto`, batch 256, seeds 0-4, critics kept):
# * walker2d and halfcheetah medium-expert at 60k updates: ReBRAC and RAORL at the paper's radius are
#   cpu_protocol_v2's trials (same seeds, budget and settings), copied into OUT/trials with their training
#   files (DONE, config.json, metrics, agent files with critics); their 10-episode robustness points stay in
#   results/cpu_protocol_v2, and the study's 20-episode sweeps below run on them. New: RAORL at 0.01, 0.03 and
#   0.1 x state std with the dataset's alpha (0.8 on both, as in cpu_protocol_v2: only the radius differs),
#   and 0.03 x state std with alpha 0.5. 40 new trials.
# * hopper medium-expert: at 60k its policies swing between falling and running and the min-Q attack raises
#   their score by slowing them (docs/cpu_protocol_v2.md). Budget rule, applied before any hopper trial of the
#   study: one ReBRAC run on tuning seed 100 (cpu-60k profile named explicitly, batch 256, evaluated every
#   5,000 updates with 10 episodes as the trials are; command in docs/radius_study.md, output in
#   results/radius_study_hopper_budget) trained to 300k updates; the budget B is the smallest of 100k, 150k,
#   200k, 250k and 300k at which the mean of its evaluations at B - 10k, B - 5k and B (the last 3 evaluations
#   of a run of B updates: ReBRAC's schedule does not depend on the total, so the run to 300k passes through
#   the run to B) is above the data's level (config.json's data.level). 60k is not a candidate: it is the
#   budget shown unreadable above. Then a grid is added below: ReBRAC, RAORL at the paper's radius and RAORL
#   at 0.03 x state std (hopper's alpha 0.9 for both), seeds 0-4, at B (15 trials). If no candidate passes,
#   hopper is left out and the docs say so. Seed 100 is never reported with the study.
#
# Robustness on every trial (new and reused): min_q (first order, 10 steps) and random attacks at eps 0,
# 0.025, 0.05, 0.075, 0.1 x state std; mass and friction 0.5-1.5 x; 20 episodes a point, episode seeds from 0.
#
# Statistics (each agent = one seed's final policy; 95% intervals are rliable's stratified bootstrap):
# * clean score: the min_q sweep's eps 0 point (20 episodes of the final agent, no attack);
# * min-Q robustness area: the report's area of the min_q curve over eps 0-0.1 (trapezoid, divided by the
#   range: a mean score over the radii); the same for random, mass and friction;
# * per RAORL variant (radius, alpha) and dataset, against ReBRAC of the same seeds:
#   - "degrades less under the min-Q attack": each agent's drop from eps 0 to its mean over the larger radii
#     (the report's rule, raorl.report.claims); held when the 95% interval of P(drop_RAORL < drop_ReBRAC) is
#     above 0.5, did not hold when below, inconclusive when it contains 0.5; not testable on a dataset where
#     neither method's mean drop is positive;
#   - clean-score cost: mean clean score of ReBRAC minus the variant's, with its interval, and P(variant >
#     ReBRAC) on clean scores;
# * best radius per dataset (for the Figure-2-style curves): the RAORL variant with the highest mean min-Q
#   area over its 5 seeds; ties go to the smaller radius; shown with its clean cost, so over-caution is seen;
# * results count only where ReBRAC has learned: its mean final score (last evaluation) at least the data's
#   level; on a dataset where it has not, the study says so and judges nothing there;
# * offline scores (no simulator; `raorl offline-robustness` on the dataset's states): the critic's value drop
#   Q(s, pi(s)) - Q(s, pi(s~)) under the min-Q attack and the action change |pi(s~) - pi(s)|, averaged over
#   the attack radii 0.025-0.1; each ranks a dataset's agents (all methods, radii and seeds) against their
#   min-Q area by Kendall tau (sign: a smaller drop or change predicts a larger area), with a 95% bootstrap
#   interval over agents. A score is recommended for choosing eps where its interval lies above 0 on every
#   study dataset; otherwise the docs say none ranks well.
# * data builds: the reused trials trained on datasets built on an Intel Xeon, the new ones on the machine
#   that builds them (docs/datasets.md: statistically equal, not identical rollouts); the report counts builds.
#
# Budget (stated before the runs; cpu_protocol_v2's measured one-core times on an Intel Xeon with AVX-512:
# RAORL 17.9 min a trial at 60k; robustness ~5 min a trial at 10 episodes a point, so ~10 at 20):
#   walker2d + halfcheetah: 40 new trials x 17.9 min = 11.9 h; robustness 60 trials x 10 min = 10 h;
#   hopper: tuning run to 300k ~1.5 h; 15 trials at B (at B = 200k about 60 min each) = 15 h; robustness 2.5 h;
#   about 41 core-hours in all (more on a slower CPU: AMD EPYC machines measured 1.2-1.8x slower).
name: radius_study
steps: 60000
batch_size: 256
seeds: 5
seed: 0
seeds_per_trial: 1
eval_every: 5000
eval_episodes: 10
profile: auto   # cpu-60k at this budget; recorded in each trial's config.json
grids:
  # reused from cpu_protocol_v2: ReBRAC and RAORL at the paper's radius (0.05 x mean |s'-s|, alpha 0.8)
  - datasets: &wh
      - raorl/walker2d/medium-expert-v0
      - raorl/halfcheetah/medium-expert-v0
    algorithms: [rebrac]
    adversary: [false, true]
  # new: the radius in state std units, the dataset's alpha (0.8)
  - datasets: *wh
    algorithms: [rebrac]
    adversary: [true]
    eps: [0.03, 0.01, 0.1]
    eps_unit: state_std
  # new: 0.03 x state std with alpha 0.5
  - datasets: *wh
    algorithms: [rebrac]
    adversary: [true]
    eps: [0.03]
    alpha: [0.5]
    eps_unit: state_std
  # hopper at the budget its rule chose (B = 100k: seed 100's evaluations at 90k, 95k and 100k averaged 64.2,
  # above the data's 45.4; docs/radius_study.md): ReBRAC, RAORL at the paper's radius, RAORL at 0.03 x std,
  # hopper's alpha 0.9 for both
  - datasets: &hopper [raorl/hopper/medium-expert-v0]
    algorithms: [rebrac]
    adversary: [false, true]
    steps: 100000
  - datasets: *hopper
    algorithms: [rebrac]
    adversary: [true]
    eps: [0.03]
    eps_unit: state_std
    steps: 100000
robustness:
  - datasets: &all3 [raorl/walker2d/medium-expert-v0, raorl/halfcheetah/medium-expert-v0, raorl/hopper/medium-expert-v0]
    algorithms: [rebrac]
    adversary: [false, true]
    attack: min_q
    eps: [0.0, 0.025, 0.05, 0.075, 0.1]
    episodes: 20
  - datasets: *all3
    algorithms: [rebrac]
    adversary: [false, true]
    attack: random
    eps: [0.0, 0.025, 0.05, 0.075, 0.1]
    episodes: 20
  - datasets: *all3
    algorithms: [rebrac]
    adversary: [false, true]
    dynamics: mass
    ratios: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
    episodes: 20
  - datasets: *all3
    algorithms: [rebrac]
    adversary: [false, true]
    dynamics: friction
    ratios: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
    episodes: 20
