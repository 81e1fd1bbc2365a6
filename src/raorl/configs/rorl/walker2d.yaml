# RORL on walker2d: RORL's published "benchmark" settings (scripts/get_config.py of its repository:
# walker2d-default, then the level's values over it), 10 critics as its README runs them; --set num_critics=2 is
# the RAORL paper's RORL-2.
# profiles.rorl-attack: its "attack" settings, published for walker2d-medium-v2 only.
defaults: {num_samples: 20, policy_smooth_reg: 1.0, q_smooth_reg: 1.0e-4, q_smooth_tau: 0.2, q_ood_eps: 0.01}
levels:
  random: {policy_smooth_eps: 0.005, q_smooth_eps: 0.005, q_ood_reg: 0.5, q_ood_uncertainty_reg: 5.0,
           q_ood_uncertainty_reg_min: 0.5, q_ood_uncertainty_decay: 1.0e-5}
  medium: {policy_smooth_eps: 0.01, q_smooth_eps: 0.01, q_ood_reg: 0.1, q_ood_uncertainty_reg: 0.1,
           q_ood_uncertainty_reg_min: 0.1, q_ood_uncertainty_decay: 0.0}
  medium-expert: {policy_smooth_eps: 0.01, q_smooth_eps: 0.01, q_ood_reg: 0.1, q_ood_uncertainty_reg: 0.1,
                  q_ood_uncertainty_reg_min: 0.1, q_ood_uncertainty_decay: 0.0}
  medium-replay: {policy_smooth_eps: 0.01, q_smooth_eps: 0.01, q_ood_reg: 0.1, q_ood_uncertainty_reg: 0.1,
                  q_ood_uncertainty_reg_min: 0.1, q_ood_uncertainty_decay: 0.0}
  expert: {policy_smooth_eps: 0.005, q_smooth_eps: 0.005, q_ood_reg: 0.5, q_ood_uncertainty_reg: 1.0,
           q_ood_uncertainty_reg_min: 0.7, q_ood_uncertainty_decay: 1.0e-6}
profiles:
  rorl-attack:
    levels:
      medium: {num_samples: 20, policy_smooth_eps: 0.07, policy_smooth_reg: 0.5, q_smooth_eps: 0.03, q_smooth_reg: 1.0e-4,
               q_smooth_tau: 0.2, q_ood_eps: 0.03, q_ood_reg: 0.5, q_ood_uncertainty_reg: 1.0,
               q_ood_uncertainty_reg_min: 0.1, q_ood_uncertainty_decay: 1.0e-6}
