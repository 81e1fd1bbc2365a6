# AntMaze on the CPU protocol (issue 15, item 4): ReBRAC vs RAORL (ReBRAC + the relaxed state adversary)
# and IQL on the locally built umaze and umaze-diverse datasets, 3 seeds each:
#   raorl data build raorl/antmaze/umaze-v0 && raorl data build raorl/antmaze/umaze-diverse-v0
#   raorl sweep antmaze_cpu --out results/antmaze_cpu, then raorl report results/antmaze_cpu
# Hyperparameters: CORL's AntMaze values (configs/rebrac/antmaze.yaml: batch 256, lrs 3e-4 / 5e-5,
# gamma 0.999, rewards x 100, per-level actor_bc/critic_bc; configs/iql/antmaze.yaml: expectile 0.9,
# temperature 10, rewards - 1), taken as they are by `profile: d4rl-1m` (no CPU tuning exists for AntMaze);
# RAORL adds the paper's umaze (eps, alpha) = (0.05, 0.9), used for umaze-diverse too
# (configs/adversary/antmaze.yaml says why). Each trial's config.json records the values and the rewards'
# scale and bias.
#
# Budget (stated before the runs), from cpu_protocol_v2's measured trial times per 60k updates at batch 256
# (one pinned core, the other busy; the Compute section of its committed report, 119 runs): ReBRAC 13.9 min,
# RAORL 17.9, IQL 6.4 per seed, evaluation included. An earlier statement used the first protocol's
# 11.9 / 16.1 / 6.5 and came to 12.6 core-hours. AntMaze's 29-number states and the same batch cost about the
# same per update.
#   200k updates:  ReBRAC 6 x 46.3 min = 4.6 h; RAORL 6 x 59.7 = 6.0 h; IQL 6 x 21.3 = 2.1 h  -> 12.7 h
#   evaluation beyond the MuJoCo trials' (Ant steps are dearer): at most ~2.5 min a trial       ->  0.8 h
#   the two datasets (1M steps each, about 7 min at ~2,500 steps/s)                             ->  0.3 h
#   total about 13.8 core-hours of the ~15 available: 200k is the largest round number of updates that
#   fits; 250k would need 17.0 h. The paper trains 1M updates.
# Scores: AntMaze's normalised score is the success rate x 100 (D4RL: reference 0 and 1); 20 episodes a
# seed give a success rate to 5 points, CORL's 100 to 1.
#
# Robustness (added once the 18 trials had finished, before any robustness point was computed; the rules
# are fixed here): `raorl sweep antmaze_cpu` again runs only these evaluations on the finished trials.
# Only umaze, where ReBRAC and RAORL reached the goal in all 20 episodes of every seed (the base above its
# data: a drop from there is measurable); on umaze-diverse ReBRAC is only at its data's level and the
# nominal scores swing by up to 60 points between evaluations, so a drop there could not be told from that
# noise. Every seed of both arms, 20 episodes a point (the training evaluation's count), D4RL's evaluation
# start and goal:
#   - the random observation attack, uniform in the L-inf ball of eps x the data's state std per dimension,
#     at the paper's radii 0-0.1; the min_q attack of the paper's Figure 2 needs the critics, which these
#     trials did not keep (their training would have to be rerun);
#   - body masses and friction coefficients at 0.5-1.5 of nominal (RAPPO's protocol, as cpu_protocol_v2).
# Claim judged as in the MuJoCo protocols: "RAORL degrades less than ReBRAC under the random attack" on
# each seed's drop from eps 0 to its mean over the larger radii (raorl.report.claims). Cost, estimated
# from one point measured before (mass 0.5, 10 episodes: 7 s with start-up; episodes end at the goal):
# 162 points of 20 episodes, under 0.5 core-hours.
#
# Seeds 3 and 4 of umaze-diverse's ReBRAC and RAORL (added 2026-12-25, before either ran; issue 42 item 4): the
# one AntMaze cell the earlier claim rested on gets the 5 seeds of the other protocols, with this file's settings
# unchanged (`seeds: 5` on its grid; the other trials keep their names and 3 seeds). Cost at the AntMaze study's
# measured rates (0.92-1.31 h per 300k ReBRAC updates, RAORL ~1.3x): ~0.7 h + ~0.9 h a seed, ~3.2 h for the four,
# counted in configs/sweeps/antmaze_medium_large.yaml's budget. They train on umaze-diverse built on the machine
# that runs them: the build is bit-exact only on one CPU model (docs/datasets.md), so seeds 3-4 may see a dataset
# that differs in its float details from the one seeds 0-2 saw, from the same recipe and behaviour checkpoint.
#   raorl sweep antmaze_cpu --backend local --out results/antmaze_cpu --only 'antmaze-umaze-diverse-v0__rebrac__*__s[34]'
name: antmaze_cpu
steps: 200000
batch_size: null     # CORL's 256 for both algorithms, from configs/
seeds: 3
seed: 0
seeds_per_trial: 1
eval_every: 20000
eval_episodes: 20
profile: d4rl-1m
grids:
  - datasets: [raorl/antmaze/umaze-v0]
    algorithms: [rebrac]
    adversary: [true, false]
  - datasets: [raorl/antmaze/umaze-diverse-v0]
    algorithms: [rebrac]
    adversary: [true, false]
    seeds: 5
  - datasets: &umazes
      - raorl/antmaze/umaze-v0
      - raorl/antmaze/umaze-diverse-v0
    algorithms: [iql]
    adversary: [false]
robustness:
  - datasets: &umaze [raorl/antmaze/umaze-v0]
    algorithms: [rebrac]
    adversary: [true, false]
    attack: random
    eps: [0.0, 0.025, 0.05, 0.075, 0.1]
    episodes: 20
  - datasets: *umaze
    algorithms: [rebrac]
    adversary: [true, false]
    dynamics: mass
    ratios: &ratios [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
    episodes: 20
  - datasets: *umaze
    algorithms: [rebrac]
    adversary: [true, false]
    dynamics: friction
    ratios: *ratios
    episodes: 20
