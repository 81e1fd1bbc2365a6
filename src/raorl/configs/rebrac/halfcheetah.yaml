# ReBRAC on halfcheetah: CORL's tuned (actor_bc, critic_bc) per level (configs/offline/rebrac/halfcheetah/).
defaults: {actor_bc: 0.001, critic_bc: 0.01}
levels:
  random: {actor_bc: 0.001, critic_bc: 0.1}
  medium: {actor_bc: 0.001, critic_bc: 0.01}
  expert: {actor_bc: 0.01, critic_bc: 0.01}
  medium-replay: {actor_bc: 0.01, critic_bc: 0.001}
  medium-expert: {actor_bc: 0.01, critic_bc: 0.1}
