# ReBRAC on walker2d: CORL's tuned (actor_bc, critic_bc) per level (configs/offline/rebrac/walker2d/).
defaults: {actor_bc: 0.05, critic_bc: 0.1}
levels:
  random: {actor_bc: 0.01, critic_bc: 0.0}
  medium: {actor_bc: 0.05, critic_bc: 0.1}
  expert: {actor_bc: 0.01, critic_bc: 0.5}
  medium-replay: {actor_bc: 0.05, critic_bc: 0.01}
  medium-expert: {actor_bc: 0.01, critic_bc: 0.01}
# Profile cpu-60k: 60k updates at batch 256 on the locally built datasets. actor_bc per level as
# selected by configs/sweeps/rebrac_cpu_tuning.yaml (seed 100, rule and grid in docs/tuning.md);
# a level not listed here keeps CORL's values above.
profiles:
  cpu-60k:
    defaults: {batch_size: 256}
    levels:
      medium: {actor_bc: 0.1}
      medium-replay: {actor_bc: 0.1}
      medium-expert: {actor_bc: 0.1}
