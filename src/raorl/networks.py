"""Flax modules shared by every algorithm: MLPs, actors, the critic ensemble and the value net.

Only modules live here; losses are in :mod:`raorl.losses` and algorithm state in :mod:`raorl.algos`.
Initialisation follows CORL's ReBRAC (PyTorch-style fan-in uniform for hidden layers, a small
uniform for output layers) because ReBRAC's published hyperparameters were tuned with it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp

Initializer = Callable[[jax.Array, Sequence[int], jnp.dtype], jax.Array]

LOG_STD_MIN = -5.0
LOG_STD_MAX = 2.0


def torch_kernel_init() -> Initializer:
    """PyTorch's default Linear init, U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (CORL's ``pytorch_init``)."""
    return nn.initializers.variance_scaling(1.0 / 3.0, "fan_in", "uniform")


def torch_bias_init(fan_in: int) -> Initializer:
    bound = 1.0 / jnp.sqrt(fan_in)

    def init(key: jax.Array, shape: Sequence[int], dtype: jnp.dtype = jnp.float32) -> jax.Array:
        return jax.random.uniform(key, shape, dtype, -bound, bound)

    return init


def uniform_init(scale: float) -> Initializer:
    def init(key: jax.Array, shape: Sequence[int], dtype: jnp.dtype = jnp.float32) -> jax.Array:
        return jax.random.uniform(key, shape, dtype, -scale, scale)

    return init


class MLP(nn.Module):
    """ReLU MLP with optional LayerNorm after every hidden activation (ReBRAC's critic uses it).

    The order Dense -> ReLU -> LayerNorm is CORL's ReBRAC (taken from EDAC).
    """

    hidden_dims: Sequence[int]
    out_dim: int
    layer_norm: bool = False
    out_scale: float | None = 1e-3
    """Half-width of the uniform init of the output layer; None gives the fan-in default."""
    bias_const: float | None = None
    """Constant init of the hidden biases (CORL's ReBRAC / EDAC: 0.1); None: PyTorch's fan-in uniform."""

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        for width in self.hidden_dims:
            fan_in = x.shape[-1]
            binit = torch_bias_init(fan_in) if self.bias_const is None else nn.initializers.constant(self.bias_const)
            x = nn.relu(nn.Dense(width, kernel_init=torch_kernel_init(), bias_init=binit)(x))
            if self.layer_norm:
                x = nn.LayerNorm()(x)
        fan_in = x.shape[-1]
        if self.out_scale is None:
            kinit, binit = torch_kernel_init(), torch_bias_init(fan_in)
        else:
            kinit, binit = uniform_init(self.out_scale), uniform_init(self.out_scale)
        return nn.Dense(self.out_dim, kernel_init=kinit, bias_init=binit)(x)


class DeterministicActor(nn.Module):
    """a = max_action * tanh(MLP(s)): the TD3+BC / ReBRAC actor."""

    action_dim: int
    hidden_dims: Sequence[int] = (256, 256, 256)
    layer_norm: bool = False
    max_action: float = 1.0
    bias_const: float | None = None

    @nn.compact
    def __call__(self, obs: jax.Array) -> jax.Array:
        out = MLP(self.hidden_dims, self.action_dim, self.layer_norm, out_scale=1e-3, bias_const=self.bias_const)(obs)
        return self.max_action * jnp.tanh(out)


class TanhGaussianActor(nn.Module):
    """Gaussian policy squashed by tanh; returns (mean, log_std) of the pre-tanh Gaussian.

    ``state_dependent_std=True`` is SAC's head (mean and log-std from the MLP); False is IQL's
    (a state-independent log-std parameter, as in the IQL paper and CORL).
    """

    action_dim: int
    hidden_dims: Sequence[int] = (256, 256)
    state_dependent_std: bool = True
    out_scale: float | None = None
    """Half-width of the uniform init of the output layer (RORL / rlkit: 1e-3); None: the fan-in default (IQL)."""
    bias_const: float | None = None
    """Constant init of the hidden biases (RORL / rlkit: 0.1); None: PyTorch's fan-in uniform."""

    @nn.compact
    def __call__(self, obs: jax.Array) -> tuple[jax.Array, jax.Array]:
        if self.state_dependent_std:
            # one output layer for both heads: the same function as rlkit's separate mean and log-std layers
            out = MLP(self.hidden_dims, 2 * self.action_dim, out_scale=self.out_scale, bias_const=self.bias_const)(obs)
            mean, log_std = jnp.split(out, 2, axis=-1)
        else:
            mean = MLP(self.hidden_dims, self.action_dim, out_scale=self.out_scale, bias_const=self.bias_const)(obs)
            log_std = self.param("log_std", nn.initializers.zeros, (self.action_dim,))
            log_std = jnp.broadcast_to(log_std, mean.shape)
        return mean, jnp.clip(log_std, LOG_STD_MIN, LOG_STD_MAX)


def tanh_gaussian_sample(
    key: jax.Array, mean: jax.Array, log_std: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """Reparameterised sample a = tanh(mean + std * z) and its log-density (SAC, Haarnoja 2018, Eq. 21)."""
    std = jnp.exp(log_std)
    pre = mean + std * jax.random.normal(key, mean.shape, mean.dtype)
    action = jnp.tanh(pre)
    logp = tanh_gaussian_log_prob(pre, mean, log_std)
    return action, logp


def tanh_gaussian_log_prob(pre_tanh: jax.Array, mean: jax.Array, log_std: jax.Array) -> jax.Array:
    """log pi(tanh(u)) with the numerically stable log(1 - tanh(u)^2) = 2(log 2 - u - softplus(-2u))."""
    z = (pre_tanh - mean) / jnp.exp(log_std)
    gauss = -0.5 * z**2 - log_std - 0.5 * jnp.log(2.0 * jnp.pi)
    log_det = 2.0 * (jnp.log(2.0) - pre_tanh - jax.nn.softplus(-2.0 * pre_tanh))
    return jnp.sum(gauss - log_det, axis=-1)


class Critic(nn.Module):
    """Q(s, a) as an MLP on the concatenation [s, a]."""

    hidden_dims: Sequence[int] = (256, 256, 256)
    layer_norm: bool = False
    bias_const: float | None = None

    @nn.compact
    def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        x = jnp.concatenate([obs, action], axis=-1)
        return MLP(self.hidden_dims, 1, self.layer_norm, out_scale=3e-3, bias_const=self.bias_const)(x).squeeze(-1)


class CriticEnsemble(nn.Module):
    """``num_critics`` independent critics evaluated in one vectorised call; output (num_critics, batch)."""

    hidden_dims: Sequence[int] = (256, 256, 256)
    layer_norm: bool = False
    num_critics: int = 2
    bias_const: float | None = None

    @nn.compact
    def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        ensemble = nn.vmap(
            Critic,
            variable_axes={"params": 0},
            split_rngs={"params": True},
            in_axes=None,
            out_axes=0,
            axis_size=self.num_critics,
        )
        return ensemble(self.hidden_dims, self.layer_norm, self.bias_const)(obs, action)


class ValueNet(nn.Module):
    """V(s), IQL's state-value function."""

    hidden_dims: Sequence[int] = (256, 256)
    layer_norm: bool = False

    @nn.compact
    def __call__(self, obs: jax.Array) -> jax.Array:
        return MLP(self.hidden_dims, 1, self.layer_norm, out_scale=3e-3)(obs).squeeze(-1)
