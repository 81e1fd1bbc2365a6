# Relaxed state adversary on walker2d, for every base algorithm (same values for all levels).
defaults: {eps_scale: 0.05, alpha: 0.8}
