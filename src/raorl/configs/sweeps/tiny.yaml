# A smoke test of the sweep machinery: two trials (ReBRAC with and without the adversary) of a
# few hundred updates on small networks, one seed, one evaluation episode, and one robustness
# point sweep. `raorl sweep tiny` runs it in a few minutes on a laptop.
name: tiny
steps: 200
batch_size: 64
seeds: 1
eval_every: 100
eval_episodes: 1
set: ["hidden_dims=[32,32]"]
grids:
  - datasets: [raorl/hopper/medium-small-v0]
    algorithms: [rebrac]
    adversary: [true, false]
robustness:
  - datasets: [raorl/hopper/medium-small-v0]
    algorithms: [rebrac]
    adversary: [true]
    attack: min_q
    eps: [0.0, 0.05]
    attack_steps: 2
    episodes: 1
