# TD3+BC on halfcheetah: the Config defaults (CORL / Fujimoto & Gu 2021) for every level.
defaults: {}
