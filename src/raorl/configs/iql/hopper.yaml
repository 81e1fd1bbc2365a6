# IQL on hopper: the IQL paper's MuJoCo setting, rewards divided by the return range and x1000
# (CORL's modify_reward), expectile 0.7, temperature 3.
defaults: {normalize_reward: true, expectile: 0.7, temperature: 3.0}
