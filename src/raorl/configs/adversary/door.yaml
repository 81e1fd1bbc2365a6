# Relaxed state adversary on Adroit door, for every base algorithm.
defaults: {eps_scale: 0.03, alpha: 0.9}
levels:
  cloned: {eps_scale: 0.05, alpha: 0.9}
