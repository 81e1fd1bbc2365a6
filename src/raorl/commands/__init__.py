"""The options of every ``raorl`` command, one config dataclass per command (its fields are the flags,
their docstrings the ``--help``).

These modules import only the standard library, tyro and :mod:`raorl.validation`, so the command
line is parsed, and a bad flag refused, before JAX, Gymnasium or matplotlib load. The library
functions take the same objects: :func:`raorl.train.train` a :class:`~raorl.commands.train.TrainConfig`,
:func:`raorl.data.behaviour.train_behaviour` a :class:`~raorl.commands.behaviour.SACConfig`.
"""
