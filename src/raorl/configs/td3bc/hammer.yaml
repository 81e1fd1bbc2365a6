# TD3+BC on Adroit hammer: the Config defaults (CORL) for every level.
defaults: {}
