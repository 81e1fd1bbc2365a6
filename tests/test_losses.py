"""Every loss against values computed by hand on tiny inputs, plus its shape checks."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl import losses


def test_ensemble_mse_per_critic() -> None:
    q = jnp.array([[1.0, 2.0], [3.0, 4.0]])
    target = jnp.array([1.0, 1.0])
    # critic 0: (0^2 + 1^2) / 2; critic 1: (2^2 + 3^2) / 2
    np.testing.assert_allclose(losses.ensemble_mse(q, target), [0.5, 6.5])


def test_ensemble_mse_does_not_differentiate_the_target() -> None:
    q = jnp.array([[1.0, 2.0]])
    grad = jax.grad(lambda t: losses.ensemble_mse(q, t).sum())(jnp.zeros(2))
    np.testing.assert_array_equal(grad, [0.0, 0.0])


def test_bc_penalty_sums_over_action_dims() -> None:
    np.testing.assert_allclose(losses.bc_penalty(jnp.array([[1.0, 2.0], [0.5, 0.0]]), jnp.zeros((2, 2))), [5.0, 0.25])


def test_rebrac_actor_loss_by_hand() -> None:
    q = jnp.array([2.0, -4.0])
    pi, a = jnp.array([[1.0], [0.0]]), jnp.zeros((2, 1))
    # lambda = 1 / mean|q| = 1/3; mean(0.5 * [1, 0] - [2, -4] / 3) = (0.5 - 2/3 + 4/3) / 2
    loss = losses.rebrac_actor_loss(q, pi, a, actor_bc=0.5)
    np.testing.assert_allclose(loss, (0.5 + 2.0 / 3.0) / 2.0, rtol=1e-6)
    # lambda is a constant: dL/dq_b = -lambda / B
    np.testing.assert_allclose(jax.grad(losses.rebrac_actor_loss)(q, pi, a, 0.5), [-1 / 6, -1 / 6], rtol=1e-6)


def test_td3bc_actor_loss_by_hand() -> None:
    q = jnp.array([2.0, -4.0])
    pi, a = jnp.array([[1.0, 0.0], [0.0, 0.0]]), jnp.zeros((2, 2))
    # lambda = 2.5 / 3; -lambda * mean(q) = 2.5 / 3; BC = mean over all 4 entries = 1/4
    loss = losses.td3bc_actor_loss(q, pi, a, alpha=2.5)
    np.testing.assert_allclose(loss, 2.5 / 3.0 + 0.25, rtol=1e-6)
    np.testing.assert_allclose(jax.grad(losses.td3bc_actor_loss)(q, pi, a, 2.5), [-2.5 / 6, -2.5 / 6], rtol=1e-6)


def test_expectile_loss_by_hand() -> None:
    # weights 0.7 for the positive, 0.3 for the negative difference: (0.7 * 4 + 0.3 * 1) / 2
    np.testing.assert_allclose(losses.expectile_loss(jnp.array([2.0, -1.0]), 0.7), 1.55, rtol=1e-6)
    # expectile 0.5 is half the mean squared error
    np.testing.assert_allclose(losses.expectile_loss(jnp.array([2.0, -1.0]), 0.5), 1.25, rtol=1e-6)


def test_awr_weights_clip_and_stop_gradient() -> None:
    adv = jnp.array([0.0, 1.0, 10.0])
    np.testing.assert_allclose(losses.awr_weights(adv, 3.0), [1.0, np.exp(3.0), 100.0], rtol=1e-6)
    np.testing.assert_array_equal(jax.grad(lambda x: losses.awr_weights(x, 3.0).sum())(adv), [0.0, 0.0, 0.0])


def test_awr_actor_loss_by_hand() -> None:
    # -mean([1 * -1, 2 * -3])
    np.testing.assert_allclose(losses.awr_actor_loss(jnp.array([1.0, 2.0]), jnp.array([-1.0, -3.0])), 3.5)


def test_target_policy_noise_is_scaled_and_clipped() -> None:
    key = jax.random.PRNGKey(0)
    raw = jax.random.normal(key, (200, 3))
    np.testing.assert_allclose(losses.target_policy_noise(key, (200, 3), 0.2, 100.0), 0.2 * raw, rtol=1e-6)
    clipped = losses.target_policy_noise(key, (200, 3), 0.2, 0.1)
    assert float(jnp.abs(clipped).max()) == pytest.approx(0.1)
    np.testing.assert_allclose(clipped, jnp.clip(0.2 * raw, -0.1, 0.1), rtol=1e-6)


@pytest.mark.parametrize(
    "call",
    [
        lambda: losses.ensemble_mse(jnp.zeros(3), jnp.zeros(3)),
        lambda: losses.ensemble_mse(jnp.zeros((2, 3)), jnp.zeros(4)),
        lambda: losses.bc_penalty(jnp.zeros((2, 3)), jnp.zeros((2, 2))),
        lambda: losses.rebrac_actor_loss(jnp.zeros((2, 1)), jnp.zeros((2, 1)), jnp.zeros((2, 1)), 0.1),
        lambda: losses.td3bc_actor_loss(jnp.zeros(2), jnp.zeros(2), jnp.zeros(2), 2.5),
        lambda: losses.expectile_loss(jnp.zeros((2, 1)), 0.7),
        lambda: losses.awr_weights(jnp.zeros((2, 1)), 3.0),
        lambda: losses.awr_actor_loss(jnp.zeros(2), jnp.zeros(3)),
    ],
)
def test_shape_errors(call) -> None:
    with pytest.raises(ValueError, match="shape"):
        call()
