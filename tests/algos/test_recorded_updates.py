"""Jitted training chunks give the states recorded before the updates were restructured.

Two checks of one property, that a refactoring changes no training result:

* everywhere: every floating-point leaf of the chunk's output (states, keys, metrics) has the recorded sum and
  L2 norm to a relative 1e-4. XLA compiles for the host CPU, so other CPUs round differently; over this
  chunk that moves these summaries by at most 3e-7 (measured against the same chunk compiled with
  ``XLA_FLAGS=--xla_cpu_max_isa=AVX2`` on an AVX-512 CPU), while a changed update moves them by far more;
* bit for bit, where the digests were recorded: the sha256 of the whole output, on the CPU identity
  (:func:`raorl.machine.cpu_identity`) and jax version that recorded it. Elsewhere that test is skipped.

A change that alters them changes training results: record new values (``python
tests/algos/test_recorded_updates.py``) only for a deliberate change of an update, never for a refactoring.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import os
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl import algos, train
from raorl.machine import cpu_identity

OBS_DIM, ACT_DIM, ROWS = 5, 3, 512
SUMMARIES = Path(__file__).with_name("recorded_updates.json")
CASES = [("rebrac", True, 2),  # the static actor/critic unroll
         ("td3bc", False, 1),  # the delayed actor step decided from the step counter
         ("iql", True, 1)]

DIGESTS: dict[tuple[str, str], dict[tuple[str, bool, int], str]] = {
    # (jax version, CPU identity pattern): {(algo, adversary, unroll period): first 16 hex digits of the sha256}.
    # The Intel digests were recorded before the family and model numbers were noted: its pattern matches any
    # AVX-512 CPU of that model name.
    ("0.10.2", "Intel(R) Xeon(R) Processor | * | x86_64 avx512f"): {
        ("rebrac", True, 2): "54bbf7348ac8ccb4", ("td3bc", False, 1): "4118caebeecb5458",
        ("iql", True, 1): "8f66a68d2f78b707"},
    ("0.10.2", "AMD EPYC | family 25 model 17 stepping 1 | x86_64 avx512f"): {
        ("rebrac", True, 2): "0ea1e21d9e183a01", ("td3bc", False, 1): "4118caebeecb5458",
        ("iql", True, 1): "8f66a68d2f78b707"},
}


def synthetic_data() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    return {"observations": rng.normal(size=(ROWS, OBS_DIM)).astype(np.float32),
            "actions": rng.uniform(-1, 1, (ROWS, ACT_DIM)).astype(np.float32),
            "rewards": rng.normal(size=ROWS).astype(np.float32),
            "next_observations": rng.normal(size=(ROWS, OBS_DIM)).astype(np.float32),
            "next_actions": rng.uniform(-1, 1, (ROWS, ACT_DIM)).astype(np.float32),
            "dones": (rng.uniform(size=ROWS) < 0.05).astype(np.float32)}


def chunk_output(algo: str, adversary: bool, period: int, updates: int = 200) -> Any:
    cfg = algos.get_config(algo, "hopper-medium-v2", hidden_dims=(16, 16), batch_size=32, total_steps=updates,
                           adversary=adversary)
    data = synthetic_data()
    state_diff = np.abs(data["next_observations"] - data["observations"]).mean(0)
    init_keys, loop_keys = jax.vmap(jax.random.split, out_axes=1)(jax.random.PRNGKey(0)[None])
    zeros = np.zeros(OBS_DIM, np.float32)
    init = jax.vmap(lambda k: algos.ALGOS[algo].init(k, OBS_DIM, ACT_DIM, cfg, zeros, zeros + 1, state_diff))
    out = train.train_chunk(jax.jit(init)(init_keys), loop_keys, {k: jnp.asarray(v) for k, v in data.items()},
                            algo, cfg, updates, period)
    return jax.device_get(out)


def digest(out: Any) -> str:
    sha = hashlib.sha256()
    for leaf in jax.tree_util.tree_leaves(out):
        sha.update(np.ascontiguousarray(leaf).tobytes())
    return sha.hexdigest()[:16]


def summaries(out: Any) -> dict[str, list[float]]:
    """[sum, L2 norm] in float64 of every floating-point leaf, by its path in the output."""
    rows = {}
    for path, leaf in jax.tree_util.tree_flatten_with_path(out)[0]:
        leaf = np.asarray(leaf)
        if leaf.dtype.kind == "f":
            x = leaf.astype(np.float64)
            rows[jax.tree_util.keystr(path)] = [float(x.sum()), float(np.sqrt((x * x).sum()))]
    return rows


def case_key(case: tuple[str, bool, int]) -> str:
    return "{}-{}-{}".format(*case)


def recorded_digest(case: tuple[str, bool, int], identity: str, jax_version: str) -> str | None:
    """The digest recorded for this case on a matching CPU identity and jax version, if any."""
    for (version, pattern), digests in DIGESTS.items():
        if version == jax_version and fnmatch.fnmatchcase(identity, pattern):
            return digests[case]
    return None


@pytest.mark.parametrize("case", CASES, ids=case_key)
def test_training_chunk_matches_the_recorded_summaries(case: tuple[str, bool, int]) -> None:
    recorded = json.loads(SUMMARIES.read_text())[case_key(case)]
    got = summaries(chunk_output(*case))
    assert list(got) == list(recorded)  # the same leaves, in the same order
    for path, (total, norm) in got.items():
        rec_total, rec_norm = recorded[path]
        # inf leaves (unbounded adversary bounds) must stay inf: assert_allclose compares them exactly; a sum's
        # tolerance is relative to the leaf's norm, as a sum of mixed signs may cancel to near zero
        np.testing.assert_allclose(norm, rec_norm, rtol=1e-4, atol=1e-6, err_msg=path)
        if np.isfinite(rec_norm):
            assert abs(total - rec_total) <= 1e-4 * rec_norm + 1e-6, path


@pytest.mark.parametrize("case", CASES, ids=case_key)
def test_training_chunk_reproduces_the_recorded_states_bit_for_bit(case: tuple[str, bool, int]) -> None:
    if os.environ.get("XLA_FLAGS"):
        pytest.skip(f"XLA_FLAGS={os.environ['XLA_FLAGS']} may change the compiled code")
    expected = recorded_digest(case, cpu_identity(), jax.__version__)
    if expected is None:
        pytest.skip(f"no digest recorded for jax {jax.__version__} on {cpu_identity()}")
    assert digest(chunk_output(*case)) == expected


def test_recorded_digests_are_found_by_cpu_identity_and_jax_version() -> None:
    case = ("rebrac", True, 2)
    amd = "AMD EPYC | family 25 model 17 stepping 1 | x86_64 avx512f"
    assert recorded_digest(case, amd, "0.10.2") == "0ea1e21d9e183a01"
    assert recorded_digest(case, "AMD EPYC | family 25 model 1 stepping 1 | x86_64 avx2", "0.10.2") is None
    assert recorded_digest(case, "Intel(R) Xeon(R) Processor | family 6 model 143 stepping 8 | x86_64 avx512f",
                           "0.10.2") == "54bbf7348ac8ccb4"
    assert recorded_digest(case, amd, "0.10.3") is None


if __name__ == "__main__":  # records the summaries (a deliberate change of an update only)
    SUMMARIES.write_text(json.dumps({case_key(c): summaries(chunk_output(*c)) for c in CASES}, indent=1) + "\n")
    print(f"wrote {SUMMARIES}; digests on {cpu_identity()}:",
          {case_key(c): digest(chunk_output(*c)) for c in CASES})
