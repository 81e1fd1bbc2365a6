"""The relaxed state adversary: radius, FGSM/PGD in closed form, the eps-ball, jit, relax."""

from __future__ import annotations

import dataclasses

import hypothesis.extra.numpy as hnp
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from raorl.adversary import AdversaryConfig, eps_from_stats, perturb, perturb_and_value, relax, value_and_state_grad

FGSM = AdversaryConfig()
PGD = dataclasses.replace(FGSM, method="pgd", pgd_steps=5)
PGD_RANDOM = dataclasses.replace(PGD, pgd_random_start=True)
KEY = jax.random.PRNGKey(0)
# one compilation per config for the property tests, whatever the example
perturb_jit = jax.jit(perturb, static_argnums=(2, 4))
W = jnp.array([[1.0, -2.0, 0.5], [0.3, 0.0, -1.0], [2.0, 1.0, 1.0]])


def wavy_value(s: jax.Array) -> jax.Array:
    """A nonlinear value whose gradient sign changes across the state space."""
    return jnp.sin(s @ W).sum(-1) + 0.1 * (s**2).sum(-1)


def test_eps_from_stats_by_hand() -> None:
    diff, std = np.array([0.1, 2.0]), np.array([0.5, 4.0])
    np.testing.assert_allclose(eps_from_stats(diff, std, 0.05, normalized=False), [0.005, 0.1])
    np.testing.assert_allclose(eps_from_stats(diff, std, 0.05, normalized=True), [0.01, 0.025])
    with pytest.raises(ValueError, match="eps_scale"):
        eps_from_stats(diff, std, -0.1, normalized=True)
    with pytest.raises(ValueError, match="shape"):
        eps_from_stats(diff, std[:1], 0.05, normalized=True)


def test_value_and_state_grad_of_a_linear_value() -> None:
    w = jnp.array([1.0, -2.0, 0.0])
    s = jnp.array([[1.0, 1.0, 1.0], [0.0, 2.0, -1.0]])
    value, aux, grad = value_and_state_grad(lambda x: (x @ w, "aux"), s)
    np.testing.assert_allclose(value, [-1.0, -4.0])
    np.testing.assert_allclose(grad, np.broadcast_to(w, (2, 3)))
    assert aux == "aux"


@pytest.mark.parametrize("cfg", [FGSM, PGD, PGD_RANDOM], ids=["fgsm", "pgd", "pgd-random"])
def test_eps_zero_is_the_identity(cfg: AdversaryConfig) -> None:
    s = jax.random.normal(KEY, (6, 3))
    np.testing.assert_array_equal(perturb(KEY, s, wavy_value, jnp.zeros(3), cfg), s)


@settings(max_examples=25, deadline=None)
@given(
    # no subnormals: XLA on CPU flushes them to zero, so a state of 3e-42 comes back as 0 even at eps 0
    s=hnp.arrays(np.float32, (4, 3), elements=st.floats(-100, 100, width=32, allow_subnormal=False)),
    eps=hnp.arrays(np.float32, (3,), elements=st.floats(0, 10, width=32, allow_subnormal=False)),
    method=st.sampled_from(["fgsm", "pgd", "pgd-random"]),
)
def test_perturbation_stays_in_the_eps_ball(s: np.ndarray, eps: np.ndarray, method: str) -> None:
    cfg = {"fgsm": FGSM, "pgd": PGD, "pgd-random": PGD_RANDOM}[method]
    adv = np.asarray(perturb_jit(KEY, jnp.asarray(s), wavy_value, jnp.asarray(eps), cfg), np.float64)
    # float32 rounding of s -+ eps may overshoot by one ulp of the result
    slack = np.spacing(np.abs(s) + eps).astype(np.float64)
    assert np.all(np.abs(adv - s) <= eps + slack)


def test_fgsm_closed_form_on_a_linear_value() -> None:
    w = jnp.array([1.0, -2.0, 0.0])
    s = jnp.array([[0.5, 1.0, 3.0]])
    eps = jnp.array([0.1, 0.2, 0.3])
    adv, clean, _ = perturb_and_value(KEY, s, lambda x: (x @ w, None), eps, FGSM)
    # s - eps * sign(w): the zero-gradient dimension stays put
    np.testing.assert_allclose(adv, [[0.4, 1.2, 3.0]], rtol=1e-6)
    np.testing.assert_allclose(clean, s @ w)
    # the value drops by sum_j eps_j |w_j| = 0.1 + 0.4
    np.testing.assert_allclose(adv @ w, s @ w - 0.5, rtol=1e-6)


def test_fgsm_and_pgd_on_a_quadratic_value() -> None:
    eps = jnp.array([1.0])

    def value(x: jax.Array) -> jax.Array:
        return (x**2).sum(-1)

    far = jnp.array([[3.0]])
    # far from the minimum both move the full radius towards it
    np.testing.assert_allclose(perturb(KEY, far, value, eps, FGSM), [[2.0]])
    np.testing.assert_allclose(perturb(KEY, far, value, eps, PGD), [[2.0]], rtol=1e-6)
    near = jnp.array([[0.3]])
    # FGSM overshoots the minimum to -0.7; PGD's steps of 0.2 go 0.1, -0.1, 0.1, -0.1, 0.1
    fgsm, pgd = perturb(KEY, near, value, eps, FGSM), perturb(KEY, near, value, eps, PGD)
    np.testing.assert_allclose(fgsm, [[-0.7]], rtol=1e-6)
    np.testing.assert_allclose(pgd, [[0.1]], atol=1e-6)
    assert float(value(pgd)[0]) < float(value(fgsm)[0])


@pytest.mark.parametrize("cfg", [FGSM, PGD, PGD_RANDOM], ids=["fgsm", "pgd", "pgd-random"])
def test_value_decreases_and_jit_agrees(cfg: AdversaryConfig) -> None:
    s = jax.random.normal(jax.random.PRNGKey(1), (64, 3))
    eps = jnp.full((3,), 0.01)
    eager = perturb(KEY, s, wavy_value, eps, cfg)
    jitted = perturb_jit(KEY, s, wavy_value, eps, cfg)
    np.testing.assert_allclose(eager, jitted, rtol=1e-6, atol=1e-7)
    # a first-order step of a small radius lowers a smooth value almost everywhere
    assert float(jnp.mean(wavy_value(eager) < wavy_value(s))) > 0.95


def test_output_carries_no_gradient() -> None:
    s = jax.random.normal(KEY, (4, 3))
    grad = jax.grad(lambda x: perturb(KEY, x, wavy_value, jnp.full((3,), 0.1), FGSM).sum())(s)
    np.testing.assert_array_equal(grad, np.zeros((4, 3)))


def test_clip_to_data_keeps_states_in_range() -> None:
    cfg = dataclasses.replace(FGSM, clip_to_data=True)
    s = jnp.array([[0.95, -0.95, 0.0]])
    low, high = -jnp.ones(3), jnp.ones(3)
    adv = perturb(KEY, s, lambda x: -(x**2).sum(-1), jnp.full((3,), 0.2), cfg, bounds=(low, high))
    # pushed outward (lower value) but stopped at the bounds; the zero-gradient dim stays
    np.testing.assert_allclose(adv, [[1.0, -1.0, 0.0]])
    with pytest.raises(ValueError, match="bounds"):
        perturb(KEY, s, wavy_value, jnp.full((3,), 0.2), cfg)


def test_relax_by_hand_and_exact_limits() -> None:
    clean, adv = jnp.array([1.0, 0.1]), jnp.array([3.0, 0.7])
    np.testing.assert_allclose(relax(clean, adv, 0.8), [0.8 * 1.0 + 0.2 * 3.0, 0.8 * 0.1 + 0.2 * 0.7], rtol=1e-6)
    np.testing.assert_array_equal(relax(clean, adv, 1.0), clean)
    np.testing.assert_allclose(relax(clean, adv, 0.0), adv)
    with pytest.raises(ValueError, match="shape"):
        relax(clean, adv[:1], 0.5)


@settings(max_examples=30, deadline=None)
@given(
    # XLA flushes subnormals to zero in any arithmetic, so they cannot survive a target computation
    clean=hnp.arrays(np.float32, (5,), elements=st.floats(-1e6, 1e6, width=32, allow_subnormal=False)),
    alpha=st.floats(0.0, 1.0),
)
def test_relax_of_equal_values_is_exact(clean: np.ndarray, alpha: float) -> None:
    # eps = 0 gives an adversarial value equal to the clean one: the target must not move by an ulp
    np.testing.assert_array_equal(relax(jnp.asarray(clean), jnp.asarray(clean), alpha), clean)
