"""raorl's RORL update against RORL's own (its SACTrainer.train_from_torch ported to float64 jax.numpy,
tests/algos/rorl_reference.py): the same to float64 precision, apart from one deliberate difference, and a check that
the comparison can fail (docs/rorl.md, "Checked against RORL's own update")."""

from __future__ import annotations

from functools import cache

import jax.numpy as jnp

from tests.algos.rorl_reference import LOSS_ROWS, PARAM_ROWS, POLICY_SMOOTH_ROW, Comparison, compare

TOLERANCE = 1e-12
"""Agreement: relative differences of the losses and absolute ones of the parameters below this (float64 rounding
gives ~1e-16; the policy-smoothing loss, ~1e-9 here, is compared absolutely)."""

comparison = cache(compare)


def disagreements(c: Comparison) -> dict[str, float]:
    """The rows whose difference is not below :data:`TOLERANCE`."""
    return {row: d for row, d in c.differences.items() if not d < TOLERANCE}


def test_raorl_update_is_rorls_to_float64_precision() -> None:
    c = comparison(exact_log_prob=True)
    assert not disagreements(c), c.differences
    assert c.policy_smooth_loss > 1e-10  # the term is on, so its agreement means something
    # the port is float64 and leaves the other tests in float32
    assert jnp.zeros(()).dtype == jnp.float32


def test_rlkits_log_prob_is_the_one_difference() -> None:
    """rlkit's log(1 - tanh(u)^2 + 1e-6), as RORL runs it, moves every term that sees log pi or the parameters it
    moved by far more than rounding and far less than a real difference (docs/rorl.md's right column)."""
    c = comparison(exact_log_prob=False)
    for row in LOSS_ROWS.values():
        assert 1e-9 < c.differences[row] < 1e-4, (row, c.differences[row])
    for row in PARAM_ROWS.values():
        assert 1e-11 < c.differences[row] < 1e-5, (row, c.differences[row])
    # the KL of Eq. 4 has no log pi: it moves only with the actor's parameters (~1e-7 on a loss of ~1e-9)
    assert c.differences[POLICY_SMOOTH_ROW] < 1e-14


def test_same_state_pairing_fails_the_comparison() -> None:
    """Eq. 3 as written (raorl's q_smooth_pairing=same_state) against RORL's code, which tiles the batch."""
    c = comparison(exact_log_prob=True, q_smooth_pairing="same_state")
    assert set(disagreements(c)) >= {LOSS_ROWS["q_smooth_loss"], PARAM_ROWS["qfs"], PARAM_ROWS["target_qfs"]}
    assert c.differences[LOSS_ROWS["q_smooth_loss"]] > 0.1
    assert c.differences[PARAM_ROWS["qfs"]] > 1e-7
