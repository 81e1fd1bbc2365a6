# TD3+BC on Adroit relocate: the Config defaults (CORL) for every level.
defaults: {}
