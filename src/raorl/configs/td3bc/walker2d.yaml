# TD3+BC on walker2d: the Config defaults (CORL / Fujimoto & Gu 2021) for every level.
defaults: {}
