# Relaxed state adversary on Adroit pen, for every base algorithm.
defaults: {eps_scale: 0.03, alpha: 0.9}
levels:
  cloned: {eps_scale: 0.01, alpha: 0.8}
  expert: {eps_scale: 0.03, alpha: 0.9}
