# IQL on Adroit hammer (CORL, configs/offline/iql/hammer/): expectile 0.8, temperature 3, raw rewards.
# CORL also uses actor dropout 0.1 here, which raorl.networks does not provide.
defaults: {expectile: 0.8, temperature: 3.0}
