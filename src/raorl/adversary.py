"""The relaxed state adversary of RAORL (paper Sec. 4.3, Eqs. 4-7, Algorithm 1), for any base algorithm.

The adversary moves each next state s' of a minibatch to the point of its L_inf ball of radius eps
(per dimension) where the algorithm's value estimate is lowest, approximated with FGSM
(Gamma(s') = s' - eps * sign(grad_s V(s'))) or with PGD. The Bellman target then uses the
alpha-relaxed mixture of the clean and the adversarial next-state values (Eq. 7):

    y = r + gamma * (1 - d) * (alpha * V(s') + (1 - alpha) * V(adv(s')))

This module knows nothing about the base algorithm: the algorithm passes ``value_fn`` (the value
it wants pushed down: min_i Q'_i(s, a~') for the TD3 family, IQL's V(s)) and evaluates the
adversarial term itself. :func:`perturb_and_value` returns the clean value from the same forward pass that
FGSM differentiates, so the adversary costs one input gradient plus one forward at adv(s').
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import jax
import jax.numpy as jnp

from raorl.commands.train import RadiusUnit
from raorl.signed_gradient import signed_descent
from raorl.validation import RULES, AtLeastOne, UnitInterval, check_fields

ValueFn = Callable[[jax.Array], tuple[jax.Array, Any]]
"""s (B, obs_dim) -> (value (B,), aux): the value the adversary lowers, plus whatever the caller reuses."""


@dataclass(frozen=True)
class AdversaryConfig:
    """The relaxed state adversary (RAORL); ``enabled=False`` leaves the base algorithm untouched."""

    __pydantic_config__ = RULES

    enabled: bool = True
    """Perturb next states and relax the Bellman target (RAORL); False trains the base algorithm."""
    eps_scale: UnitInterval = 0.05
    """Radius per dimension as a fraction of radius_unit (paper: 0.03-0.1 of the mean |s' - s|)."""
    radius_unit: RadiusUnit = "state_change"
    """What eps_scale is a fraction of, per state dimension: state_change = the dataset's mean |s' - s| (paper
    Sec. 4.4); state_std = the dataset's state std (the unit `raorl robustness` attacks in)."""
    alpha: UnitInterval = 0.9
    """Weight of the clean target in the relaxed target, Eq. 7 (paper: 0.7-0.9; 1 = no adversary)."""
    method: Literal["fgsm", "pgd"] = "fgsm"
    """fgsm: one signed gradient step of size eps (the paper); pgd: pgd_steps projected steps of eps/pgd_steps."""
    pgd_steps: AtLeastOne = 5
    """Number of projected signed-gradient steps when method is pgd."""
    pgd_random_start: bool = False
    """Start PGD from a uniform point of the eps-ball (Madry et al. 2018); off so PGD's first step is FGSM's direction."""
    action: Literal["clean", "perturbed"] = "clean"
    """Action in the adversarial term: clean = pi'(s'), as Algorithm 1 line 7 writes Q'(adv(s'), pi(s')), and FGSM
    differentiates Q' with that action held; perturbed = pi'(adv(s')), the gradient flowing through the target
    actor too (ReBRAC: +38% FLOPs per update over the base algorithm instead of +25%)."""
    penalty_at: Literal["clean", "perturbed"] = "clean"
    """Where ReBRAC's next-action penalty ||a~ - a'||^2 is taken in the adversarial term when action is perturbed:
    clean = at the clean next action (the dataset's a' was taken at s', not at adv(s')); perturbed = at pi'(adv(s'))."""
    clip_to_data: bool = False
    """Clip adv(s') to the dataset's per-dimension observation range; off as in the paper, where eps is small
    (a fraction of one step's state change) and the ball rarely leaves the data's range."""

    def __post_init__(self) -> None:
        check_fields(self)


def radius_scale(unit: RadiusUnit, state_diff: Any, state_std: Any) -> Any:
    """The raw per-dimension scale that eps_scale multiplies: the dataset's mean |s' - s| (``state_change``,
    paper Sec. 4.4) or its state std (``state_std``); both (obs_dim,) arrays of raw observations."""
    if unit == "state_change":
        return state_diff
    if unit == "state_std":
        return state_std
    raise ValueError(f"radius_unit={unit!r}: choose state_change or state_std")


def eps_from_stats(scale: Any, obs_std: Any, eps_scale: float, normalized: bool) -> Any:
    """Per-dimension radius eps_scale * scale in the units the networks see (paper Sec. 4.4).

    ``scale`` (:func:`radius_scale`: mean |s' - s| or the state std) is measured on raw observations; when the
    train loop normalises states by ``obs_std`` the radius is divided by it too, so the ball is the same set of
    raw states. Works on numpy and jax arrays alike.
    """
    if eps_scale < 0:
        raise ValueError(f"eps_scale={eps_scale}: must be >= 0")
    if len(scale.shape) != 1 or scale.shape != obs_std.shape:
        raise ValueError(f"scale, obs_std: expected equal (obs_dim,) shapes, got {scale.shape} and {obs_std.shape}")
    eps = eps_scale * scale
    return eps / obs_std if normalized else eps


def value_and_state_grad(value_fn: ValueFn, states: jax.Array) -> tuple[jax.Array, Any, jax.Array]:
    """(V(s), aux, dV/ds) from one forward pass and one input backward pass (the FGSM gradient).

    Values of different rows do not interact (per-sample networks), so the gradient of sum_b V(s_b)
    is every row's own gradient.
    """
    value, vjp_fn, aux = jax.vjp(value_fn, states, has_aux=True)
    (grad,) = vjp_fn(jnp.ones_like(value))
    return value, aux, grad


def perturb_and_value(
    key: jax.Array,
    next_obs: jax.Array,
    value_fn: ValueFn,
    eps: jax.Array,
    cfg: AdversaryConfig,
    bounds: tuple[jax.Array, jax.Array] | None = None,
) -> tuple[jax.Array, jax.Array, Any]:
    """adv(s') (stop-gradient'ed, |adv(s') - s'|_inf <= eps per dimension) and the clean ``value_fn(s')``.

    FGSM (paper Sec. 4.3): adv(s') = s' - eps * sign(grad_s V(s')), reusing the forward pass that
    yields the clean value. PGD: ``pgd_steps`` steps s <- Proj(s - eps/k * sign(grad V(s))) onto the
    eps-ball around s' (and onto ``bounds`` when ``cfg.clip_to_data``). ``key`` is used only for PGD's
    random start. Callers skip this function when ``cfg.enabled`` is False.
    """
    if next_obs.ndim != 2 or eps.shape != next_obs.shape[-1:]:
        raise ValueError(f"next_obs, eps: expected (B, obs_dim) and (obs_dim,), got {next_obs.shape} and {eps.shape}")
    if cfg.clip_to_data and bounds is None:
        raise ValueError("clip_to_data=True needs the dataset's observation bounds")
    clean, aux, grad = value_and_state_grad(value_fn, next_obs)
    lo, hi = next_obs - eps, next_obs + eps
    if cfg.clip_to_data:
        lo, hi = jnp.maximum(lo, bounds[0]), jnp.minimum(hi, bounds[1])

    def state_grad(s: jax.Array) -> jax.Array:
        return value_and_state_grad(value_fn, s)[2]

    if cfg.method == "fgsm":
        adv = signed_descent(state_grad, next_obs, lo, hi, eps, 1, first_grad=grad)
    else:
        start = next_obs
        if cfg.pgd_random_start:
            start = jnp.clip(next_obs + jax.random.uniform(key, next_obs.shape, minval=-1.0, maxval=1.0) * eps, lo, hi)
            grad = state_grad(start)
        # the first step uses the gradient of the shared clean forward pass (or of the random start)
        adv = signed_descent(state_grad, start, lo, hi, eps / cfg.pgd_steps, cfg.pgd_steps, first_grad=grad)
    return jax.lax.stop_gradient(adv), clean, aux


def perturb(
    key: jax.Array,
    next_obs: jax.Array,
    value_fn: Callable[[jax.Array], jax.Array],
    eps: jax.Array,
    cfg: AdversaryConfig,
    bounds: tuple[jax.Array, jax.Array] | None = None,
) -> jax.Array:
    """adv(s') for a plain ``value_fn(s) -> (B,)``; see :func:`perturb_and_value`."""
    return perturb_and_value(key, next_obs, lambda s: (value_fn(s), None), eps, cfg, bounds)[0]


def relax(clean: jax.Array, adversarial: jax.Array, alpha: float) -> jax.Array:
    """alpha * clean + (1 - alpha) * adversarial: the relaxed state-adversarial target (paper Eq. 7, Alg. 1 line 7).

    Written as clean + (1 - alpha) * (adversarial - clean) so that alpha = 1, or an adversarial
    value equal to the clean one (eps = 0), returns ``clean`` bit for bit.
    """
    if clean.shape != adversarial.shape:
        raise ValueError(f"clean, adversarial: shapes differ, {clean.shape} vs {adversarial.shape}")
    return clean + (1.0 - alpha) * (adversarial - clean)

