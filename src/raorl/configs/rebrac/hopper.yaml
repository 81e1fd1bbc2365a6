# ReBRAC on hopper: CORL's tuned (actor_bc, critic_bc) per level (configs/offline/rebrac/hopper/).
# Other hyperparameters are the Config defaults (CORL's MuJoCo values).
defaults: {actor_bc: 0.01, critic_bc: 0.01}
levels:
  random: {actor_bc: 0.001, critic_bc: 0.01}
  medium: {actor_bc: 0.01, critic_bc: 0.01}
  expert: {actor_bc: 0.1, critic_bc: 0.1}
  medium-replay: {actor_bc: 0.05, critic_bc: 0.5}
  medium-expert: {actor_bc: 0.1, critic_bc: 0.01}
# Profile cpu-60k: 60k updates at batch 256 on the locally built datasets. actor_bc per level as
# selected by configs/sweeps/rebrac_cpu_tuning.yaml (seed 100, rule and grid in docs/tuning.md);
# a level not listed here keeps CORL's values above.
profiles:
  cpu-60k:
    defaults: {batch_size: 256}
    levels:
      medium: {actor_bc: 0.3}
      medium-expert: {actor_bc: 0.3}
      medium-replay: {actor_bc: 0.3}
      # the quick start (`raorl train` with no arguments: RAORL at batch 256 on raorl/hopper/medium-small-v0,
      # 20k updates when this was chosen, 15k since docs/quickstart.md's time rule): of actor_bc 0.1 and 0.3 on
      # seed 100 at 20k, 0.1 ended at 20.1 and 0.3 at 34.2 (the data's mean is 28.6); README gives the
      # reporting seeds' figures
      medium-small: {actor_bc: 0.3}
