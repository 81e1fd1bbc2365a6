# IQL on AntMaze (IQL paper, CORL): expectile 0.9, temperature 10, rewards - 1.
defaults: {expectile: 0.9, temperature: 10.0, reward_bias: -1.0}
