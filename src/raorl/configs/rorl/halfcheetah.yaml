# RORL on halfcheetah: RORL's published "benchmark" settings (scripts/get_config.py of its repository:
# halfcheetah-default, then the level's values over it; no OOD term on halfcheetah), 10 critics as its README
# runs them; --set num_critics=2 is the RAORL paper's RORL-2.
# profiles.rorl-attack: its "attack" settings, published for halfcheetah-medium-v2 only.
defaults: {policy_smooth_reg: 0.1, q_smooth_reg: 1.0e-4, q_smooth_tau: 0.2, q_ood_eps: 0.0, q_ood_reg: 0.0,
           q_ood_uncertainty_reg: 0.0, q_ood_uncertainty_reg_min: 0.0, q_ood_uncertainty_decay: 0.0}
levels:
  random: {num_samples: 20, policy_smooth_eps: 0.001, q_smooth_eps: 0.001}
  medium: {num_samples: 10, policy_smooth_eps: 0.001, q_smooth_eps: 0.001}
  medium-expert: {num_samples: 10, policy_smooth_eps: 0.001, q_smooth_eps: 0.001}
  medium-replay: {num_samples: 10, policy_smooth_eps: 0.001, q_smooth_eps: 0.001}
  expert: {num_samples: 10, policy_smooth_eps: 0.005, q_smooth_eps: 0.005}
profiles:
  rorl-attack:
    levels:
      medium: {num_samples: 20, policy_smooth_eps: 0.05, policy_smooth_reg: 1.0, q_smooth_eps: 0.03, q_smooth_reg: 1.0e-4,
               q_smooth_tau: 0.2, q_ood_eps: 0.0, q_ood_reg: 0.0, q_ood_uncertainty_reg: 0.0,
               q_ood_uncertainty_reg_min: 0.0, q_ood_uncertainty_decay: 0.0}
