# ReBRAC on Adroit hammer (CORL, configs/offline/rebrac/hammer/): batch 256, learning rates 3e-4, raw states.
# The family default is the cloned level's penalties.
defaults:
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  batch_size: 256
  actor_bc: 0.1
  critic_bc: 0.5
levels:
  human: {actor_bc: 0.01, critic_bc: 0.5}
  cloned: {actor_bc: 0.1, critic_bc: 0.5}
  expert: {actor_bc: 0.01, critic_bc: 0.01}
