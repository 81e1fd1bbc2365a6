# TD3+BC on Adroit door: the Config defaults (CORL) for every level.
defaults: {}
