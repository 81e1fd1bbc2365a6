# Relaxed state adversary on Adroit relocate, for every base algorithm (same values for all levels).
defaults: {eps_scale: 0.03, alpha: 0.9}
