"""SAC-N's and RORL's losses (raorl.losses) against values computed by hand on tiny inputs, plus their shape checks."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl import losses


def test_sac_actor_loss_by_hand_and_alpha_held() -> None:
    logp, q = jnp.array([-1.0, 2.0]), jnp.array([3.0, -1.0])
    # mean(0.5 * -1 - 3, 0.5 * 2 + 1) = mean(-3.5, 2)
    np.testing.assert_allclose(losses.sac_actor_loss(logp, q, 0.5), -0.75, rtol=1e-6)
    assert float(jax.grad(losses.sac_actor_loss, argnums=2)(logp, q, jnp.asarray(0.5))) == 0.0
    # dL/dlogp = alpha / B, dL/dq = -1 / B
    np.testing.assert_allclose(jax.grad(losses.sac_actor_loss)(logp, q, 0.5), [0.25, 0.25], rtol=1e-6)
    np.testing.assert_allclose(jax.grad(losses.sac_actor_loss, argnums=1)(logp, q, 0.5), [-0.5, -0.5], rtol=1e-6)


def test_sac_alpha_loss_by_hand() -> None:
    logp = jnp.array([-1.0, -3.0])
    # -(0.3 * mean(-1 - 2, -3 - 2)) = 1.2; d/dlog alpha = -mean(logp + H) = 4; log-probabilities held
    np.testing.assert_allclose(losses.sac_alpha_loss(jnp.asarray(0.3), logp, -2.0), 1.2, rtol=1e-6)
    np.testing.assert_allclose(jax.grad(losses.sac_alpha_loss)(jnp.asarray(0.3), logp, -2.0), 4.0, rtol=1e-6)
    np.testing.assert_array_equal(jax.grad(losses.sac_alpha_loss, argnums=1)(jnp.asarray(0.3), logp, -2.0), [0.0, 0.0])


def test_gaussian_symmetric_kl_by_hand() -> None:
    # N(0, 1) vs N(1, 2^2): KL(p||q) = ln 2 + (1 + 1) / 8 - 1/2, KL(q||p) = -ln 2 + (4 + 1) / 2 - 1/2; sum 1.75
    mean_p, log_std_p = jnp.zeros((1, 2)), jnp.zeros((1, 2))
    mean_q, log_std_q = jnp.ones((1, 2)), jnp.full((1, 2), math.log(2.0))
    np.testing.assert_allclose(losses.gaussian_symmetric_kl(mean_p, log_std_p, mean_q, log_std_q), [3.5], rtol=1e-6)
    np.testing.assert_allclose(losses.gaussian_symmetric_kl(mean_q, log_std_q, mean_p, log_std_p), [3.5], rtol=1e-6)
    assert float(losses.gaussian_symmetric_kl(mean_q, log_std_q, mean_q, log_std_q)[0]) == pytest.approx(0.0, abs=1e-7)


def test_max_over_samples_takes_each_states_worst_sample() -> None:
    values = jnp.array([[1.0, 3.0], [2.0, 0.0]])
    np.testing.assert_allclose(losses.max_over_samples(values), 2.5)
    # only the maxima receive gradient, 1/B each
    np.testing.assert_allclose(jax.grad(losses.max_over_samples)(values), [[0.0, 0.5], [0.5, 0.0]])


def test_asymmetric_smoothing_weights_the_two_signs() -> None:
    # tau = 0.2: a perturbed value above the clean one (d = 2) costs (1 - tau) d^2, one below it (d = -1) tau d^2
    np.testing.assert_allclose(losses.asymmetric_smoothing(jnp.array([2.0, -1.0, 0.0]), 0.2), [3.2, 0.2, 0.0], rtol=1e-6)


def test_ood_penalty_by_hand() -> None:
    # two critics, two samples; unbiased std over critics: sqrt(2) for the first sample, 0 for the second
    q = jnp.array([[1.0, 0.0], [3.0, 0.0]])
    # the pseudo-target is w * std below every critic: mean([2 w^2, 0, 2 w^2, 0]) = w^2
    np.testing.assert_allclose(losses.ood_penalty(q, 1.0), 1.0, rtol=1e-6)
    np.testing.assert_allclose(losses.ood_penalty(q, 2.0), 4.0, rtol=1e-6)
    # the target is held: dL/dq = 2 w std / 4, pushing both critics of the uncertain sample down
    r2 = math.sqrt(2.0) / 2.0
    np.testing.assert_allclose(jax.grad(losses.ood_penalty)(q, 1.0), [[r2, 0.0], [r2, 0.0]], rtol=1e-6)
    with pytest.raises(ValueError, match="at least 2 critics"):
        losses.ood_penalty(jnp.zeros((1, 3)), 1.0)


def test_decayed_weight_falls_to_its_floor() -> None:
    steps = jnp.array([0, 1_000_000, 3_000_000, 5_000_000])
    np.testing.assert_allclose(losses.decayed_weight(steps, 3.0, 1.0, 1e-6), [3.0, 2.0, 1.0, 1.0], rtol=1e-6)
    np.testing.assert_allclose(losses.decayed_weight(jnp.asarray(7), 0.1, 0.1, 0.0), 0.1)


@pytest.mark.parametrize(
    "call",
    [
        lambda: losses.sac_actor_loss(jnp.zeros(2), jnp.zeros(3), 1.0),
        lambda: losses.sac_alpha_loss(jnp.zeros(()), jnp.zeros((2, 1)), -1.0),
        lambda: losses.gaussian_symmetric_kl(jnp.zeros((2, 3)), jnp.zeros((2, 3)), jnp.zeros((2, 2)), jnp.zeros((2, 3))),
        lambda: losses.max_over_samples(jnp.zeros(3)),
        lambda: losses.ood_penalty(jnp.zeros(3), 1.0),
    ],
)
def test_shape_errors(call) -> None:
    with pytest.raises(ValueError, match="shape"):
        call()
