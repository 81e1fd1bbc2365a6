# Relaxed state adversary on hopper, for every base algorithm: eps_scale (fraction of the mean
# |s' - s| per dimension) and alpha (weight of the clean target, paper Eq. 7).
# The paper publishes no per-dataset table, only its grids: eps_scale in {0.03, 0.05, 0.08, 0.1},
# alpha in {0.7, 0.8, 0.9} (Section 4.4). random and expert levels use the defaults.
# medium: 0.03, the grid's smallest value. Until 2026-12 this file said 0.003, outside the grid
# (most likely 0.03 with a zero too many); the first CPU protocol's hopper-medium RAORL trials ran
# with 0.003 (their config.json records it), cpu_protocol_v2 runs with 0.03.
defaults: {eps_scale: 0.05, alpha: 0.9}
levels:
  medium: {eps_scale: 0.03, alpha: 0.9}
  medium-replay: {eps_scale: 0.05, alpha: 0.9}
  medium-expert: {eps_scale: 0.05, alpha: 0.9}
