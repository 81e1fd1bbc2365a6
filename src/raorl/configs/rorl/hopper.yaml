# RORL on hopper: RORL's published "benchmark" settings (scripts/get_config.py of its repository: hopper-default,
# then the level's values over it), run with 10 critics as its README does; --set num_critics=2 is the RAORL
# paper's RORL-2. RORL trained them at 3000 epochs x 1000 updates of batch 256 with normalised states.
# profiles.rorl-attack: its "attack" settings, published for hopper-medium-v2 only.
defaults: {num_samples: 20, policy_smooth_eps: 0.005, policy_smooth_reg: 0.1, q_smooth_eps: 0.005, q_smooth_reg: 1.0e-4,
           q_smooth_tau: 0.2, q_ood_eps: 0.01, q_ood_reg: 0.5, q_ood_uncertainty_decay: 1.0e-6}
levels:
  random: {q_ood_uncertainty_reg: 1.0, q_ood_uncertainty_reg_min: 0.5}
  medium: {q_ood_uncertainty_reg: 2.0, q_ood_uncertainty_reg_min: 0.1}
  medium-expert: {q_ood_uncertainty_reg: 3.0, q_ood_uncertainty_reg_min: 1.0}
  medium-replay: {q_ood_uncertainty_reg: 0.1, q_ood_uncertainty_reg_min: 0.0}
  expert: {q_ood_uncertainty_reg: 4.0, q_ood_uncertainty_reg_min: 1.0}
profiles:
  rorl-attack:
    levels:
      medium: {num_samples: 20, policy_smooth_eps: 0.01, policy_smooth_reg: 0.1, q_smooth_eps: 0.01, q_smooth_reg: 1.0e-4,
               q_smooth_tau: 0.2, q_ood_eps: 0.03, q_ood_reg: 0.5, q_ood_uncertainty_reg: 2.0,
               q_ood_uncertainty_reg_min: 0.1, q_ood_uncertainty_decay: 1.0e-6}
