# SAC-N on hopper: the settings RORL's repository runs SAC-10 with (its trainer's defaults, --norm_input, batch 256);
# it publishes no per-dataset values for SAC-N, so every level uses these. --set num_critics=2 for SAC-2.
defaults: {num_critics: 10, actor_lr: 3.0e-4, critic_lr: 3.0e-4, alpha_lr: 3.0e-4, batch_size: 256, normalize_states: true}
