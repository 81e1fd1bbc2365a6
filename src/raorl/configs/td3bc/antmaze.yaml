# TD3+BC on AntMaze: rewards - 1 (CORL's modify_reward), otherwise the Config defaults.
defaults: {reward_bias: -1.0}
