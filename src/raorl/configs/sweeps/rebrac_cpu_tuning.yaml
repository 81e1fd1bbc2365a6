# Tuning ReBRAC's behaviour-cloning weights for the CPU budget (60k updates at batch 256), the way
# the ReBRAC paper tuned its own: a grid per dataset, one tuning seed that is never reported.
# `raorl sweep rebrac_cpu_tuning --out results/rebrac_cpu_tuning`; the table of the grid is
# docs/tuning.md (`raorl tuning-table results/rebrac_cpu_tuning`).
#
# Why: CORL's per-dataset (actor_bc, critic_bc) were tuned on D4RL at 1M updates of batch 1024. At
# 60k x 256 on the locally built datasets they let the actor leave the data before the critic has
# converged (the first CPU protocol: ReBRAC 12.4 on hopper-medium, whose data scores 28.4).
#
# Grid: actor_bc in {0.01, 0.03, 0.1, 0.3} at CORL's critic_bc of each dataset (configs/rebrac/),
# all other hyperparameters CORL's; ReBRAC without the adversary; 9 datasets -> 36 trials.
# Seed 100 only. Reporting seeds are 0-4 (configs/sweeps/cpu_protocol_v2.yaml); no tuning trial
# is ever reported as a result.
#
# Selection rule, fixed before the runs: per dataset, the actor_bc whose trial has the highest mean
# D4RL-normalised score over its last three evaluations (50k, 55k and 60k updates, 10 episodes
# each). A tie (equal to 0.1 points) goes to the smaller actor_bc. critic_bc stays CORL's.
# (A second stage, critic_bc 0.1 at the selected actor_bc, runs only if the budget below leaves
# room; it did not, see docs/tuning.md.)
#
# Budget: ReBRAC trials of 60k x 256 took 7.7-15.5 min (mean 11.9) of one pinned core in the first
# CPU protocol (results/cpu_protocol, DONE duration_s): 36 x 11.9 min = 7.1 core-hours, 3.6 h of
# wall time on the 2-core machine with one single-threaded trial per core.
name: rebrac_cpu_tuning
steps: 60000
batch_size: 256
seeds: 1
seed: 100
seeds_per_trial: 1
eval_every: 5000
eval_episodes: 10
grids:
  - datasets: &all9
      - raorl/hopper/medium-replay-v0
      - raorl/halfcheetah/medium-replay-v0
      - raorl/walker2d/medium-replay-v0
      - raorl/hopper/medium-v0
      - raorl/halfcheetah/medium-v0
      - raorl/walker2d/medium-v0
      - raorl/hopper/medium-expert-v0
      - raorl/halfcheetah/medium-expert-v0
      - raorl/walker2d/medium-expert-v0
    algorithms: [rebrac]
    adversary: [false]
    set: [actor_bc=0.01]
    tag: abc0.01
  - datasets: *all9
    algorithms: [rebrac]
    adversary: [false]
    set: [actor_bc=0.03]
    tag: abc0.03
  - datasets: *all9
    algorithms: [rebrac]
    adversary: [false]
    set: [actor_bc=0.1]
    tag: abc0.1
  - datasets: *all9
    algorithms: [rebrac]
    adversary: [false]
    set: [actor_bc=0.3]
    tag: abc0.3
