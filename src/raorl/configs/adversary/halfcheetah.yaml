# Relaxed state adversary on halfcheetah, for every base algorithm (same values for all levels).
defaults: {eps_scale: 0.05, alpha: 0.8}
