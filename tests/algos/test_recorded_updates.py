"""Jitted training chunks give, bit for bit, the states recorded before the updates were restructured.

The digests were recorded with jax 0.10.2 on an x86-64 CPU with AVX-512; another XLA version, platform
or vector width may round differently (XLA compiles for the host's instruction set), so the test runs
only there. A change that alters them changes training results: record
new digests only for a deliberate change of an update, never for a refactoring.
"""

from __future__ import annotations

import hashlib
import platform

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from raorl import algos, train

OBS_DIM, ACT_DIM, ROWS = 5, 3, 512

RECORDED = {
    # (algo, adversary, unroll period of train_chunk): sha256 of (states, keys, metrics), first 16 hex digits
    ("rebrac", True, 2): "54bbf7348ac8ccb4",  # the static actor/critic unroll
    ("td3bc", False, 1): "4118caebeecb5458",  # the delayed actor step decided from the step counter
    ("iql", True, 1): "8f66a68d2f78b707",
}


def _has_avx512() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            return any(line.startswith("flags") and " avx512f" in line for line in f)
    except OSError:
        return False


pytestmark = pytest.mark.skipif(jax.__version__ != "0.10.2" or platform.machine() != "x86_64" or not _has_avx512(),
                                reason="digests recorded with jax 0.10.2 on an x86-64 CPU with AVX-512")


def synthetic_data() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    return {"observations": rng.normal(size=(ROWS, OBS_DIM)).astype(np.float32),
            "actions": rng.uniform(-1, 1, (ROWS, ACT_DIM)).astype(np.float32),
            "rewards": rng.normal(size=ROWS).astype(np.float32),
            "next_observations": rng.normal(size=(ROWS, OBS_DIM)).astype(np.float32),
            "next_actions": rng.uniform(-1, 1, (ROWS, ACT_DIM)).astype(np.float32),
            "dones": (rng.uniform(size=ROWS) < 0.05).astype(np.float32)}


def chunk_digest(algo: str, adversary: bool, period: int, updates: int = 200) -> str:
    cfg = algos.get_config(algo, "hopper-medium-v2", hidden_dims=(16, 16), batch_size=32, total_steps=updates,
                           adversary=adversary)
    data = synthetic_data()
    state_diff = np.abs(data["next_observations"] - data["observations"]).mean(0)
    init_keys, loop_keys = jax.vmap(jax.random.split, out_axes=1)(jax.random.PRNGKey(0)[None])
    zeros = np.zeros(OBS_DIM, np.float32)
    init = jax.vmap(lambda k: algos.ALGOS[algo].init(k, OBS_DIM, ACT_DIM, cfg, zeros, zeros + 1, state_diff))
    out = train.train_chunk(jax.jit(init)(init_keys), loop_keys, {k: jnp.asarray(v) for k, v in data.items()},
                            algo, cfg, updates, period)
    digest = hashlib.sha256()
    for leaf in jax.tree_util.tree_leaves(jax.device_get(out)):
        digest.update(np.ascontiguousarray(leaf).tobytes())
    return digest.hexdigest()[:16]


@pytest.mark.parametrize(("algo", "adversary", "period"), list(RECORDED))
def test_training_chunk_reproduces_the_recorded_states(algo: str, adversary: bool, period: int) -> None:
    assert chunk_digest(algo, adversary, period) == RECORDED[(algo, adversary, period)]
