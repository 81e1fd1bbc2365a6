# ReBRAC on hopper: CORL's tuned (actor_bc, critic_bc) per level (configs/offline/rebrac/hopper/).
# Other hyperparameters are the Config defaults (CORL's MuJoCo values).
defaults: {actor_bc: 0.01, critic_bc: 0.01}
levels:
  random: {actor_bc: 0.001, critic_bc: 0.01}
  medium: {actor_bc: 0.01, critic_bc: 0.01}
  expert: {actor_bc: 0.1, critic_bc: 0.1}
  medium-replay: {actor_bc: 0.05, critic_bc: 0.5}
  medium-expert: {actor_bc: 0.1, critic_bc: 0.01}
