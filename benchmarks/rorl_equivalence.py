"""docs/rorl.md's table "Checked against RORL's own update": raorl's RORL update against RORL's, ported to float64.

Runs the comparison of ``tests/algos/rorl_reference.py`` (RORL's ``SACTrainer.train_from_torch`` ported op by op,
3 updates from raorl's initial parameters with the same batches and draws) twice, with the exact log(1 - tanh^2)
and with rlkit's log(1 - tanh^2 + 1e-6), and prints the markdown table of both, the machine and jax's version.
``--q-smooth-pairing same_state`` runs raorl with Eq. 3 as written instead of RORL's tiled pairing (the check that
the comparison can fail).

Usage: ``python benchmarks/rorl_equivalence.py [--q-smooth-pairing same_state]``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import jax
import tyro

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root: the port lives in tests/
from tests.algos.rorl_reference import POLICY_SMOOTH_ROW, UPDATES, Comparison, compare  # noqa: E402

from raorl.machine import cpu_identity  # noqa: E402


@dataclass(frozen=True)
class Args:
    q_smooth_pairing: Literal["tiled", "same_state"] = "tiled"
    """raorl's Q-smoothing pairing (the port always pairs as RORL's code: tiled)."""


def _sci(x: float) -> str:
    """2.2e-16 as docs/rorl.md writes it (0 for an exact match)."""
    return "0" if x == 0 else f"{x:.1e}".replace("e-0", "e-").replace("e+00", "")


def table(exact: Comparison, rlkit: Comparison) -> str:
    """The markdown table of docs/rorl.md: one row per compared quantity, the port's two log-probabilities."""
    lines = [f"| compared over {UPDATES} updates | port with the exact log(1 - tanh^2) "
             "| port with rlkit's log(1 - tanh^2 + 1e-6) |", "|---|---|---|"]
    for row, d in exact.differences.items():
        label = f"{row} (the loss is ~{_sci(exact.policy_smooth_loss)})" if row == POLICY_SMOOTH_ROW else row
        lines.append(f"| {label} | {_sci(d)} | {_sci(rlkit.differences[row])} |")
    return "\n".join(lines)


def main() -> None:
    args = tyro.cli(Args)
    exact, rlkit = (compare(exact_log_prob, args.q_smooth_pairing) for exact_log_prob in (True, False))
    print(table(exact, rlkit))
    print(f"\nq_smooth_pairing={args.q_smooth_pairing}; machine: {cpu_identity()}; jax {jax.__version__}")


if __name__ == "__main__":
    main()
