# Relaxed state adversary on hopper, for every base algorithm: eps_scale (fraction of the mean
# |s' - s| per dimension) and alpha (weight of the clean target, paper Eq. 7).
# random and expert levels have no published value; they use the defaults.
defaults: {eps_scale: 0.05, alpha: 0.9}
levels:
  medium: {eps_scale: 0.003, alpha: 0.9}
  medium-replay: {eps_scale: 0.05, alpha: 0.9}
  medium-expert: {eps_scale: 0.05, alpha: 0.9}
