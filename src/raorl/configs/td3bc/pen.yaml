# TD3+BC on Adroit pen: the Config defaults (CORL) for every level.
defaults: {}
