"""Adroit hand datasets built locally: pen's expert and cloned levels in D4RL's recipe (:mod:`raorl.data.adroit.build`)."""
