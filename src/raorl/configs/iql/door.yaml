# IQL on Adroit door (CORL, configs/offline/iql/door/): expectile 0.8, temperature 3, raw rewards.
# CORL also uses actor dropout 0.1 here, which raorl.networks does not provide.
defaults: {expectile: 0.8, temperature: 3.0}
