# ReBRAC on AntMaze (CORL, configs/offline/rebrac/antmaze/): smaller batch and learning rates,
# gamma 0.999, rewards x 100 (CORL's normalize_reward for AntMaze), raw states.
defaults:
  actor_lr: 3.0e-4
  critic_lr: 5.0e-5
  batch_size: 256
  gamma: 0.999
  reward_scale: 100.0
  normalize_states: false
  actor_bc: 0.003
  critic_bc: 0.002
levels:
  umaze: {actor_bc: 0.003, critic_bc: 0.002}
  umaze-diverse: {actor_bc: 0.003, critic_bc: 0.001}
  medium-play: {actor_bc: 0.001, critic_bc: 0.0005}
  medium-diverse: {actor_bc: 0.001, critic_bc: 0.0}
  large-play: {actor_bc: 0.002, critic_bc: 0.001}
  large-diverse: {actor_bc: 0.002, critic_bc: 0.002}
