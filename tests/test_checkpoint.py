"""raorl.checkpoint: safetensors parameters (round trip, reproducible bytes) and msgpack states."""

from __future__ import annotations

from pathlib import Path

import jax.numpy as jnp
import numpy as np
from safetensors import safe_open

from raorl.checkpoint import file_sha256, load_params, load_state, save_params, save_state


def test_params_round_trip_with_metadata(tmp_path: Path) -> None:
    params = {"Dense_0": {"kernel": jnp.arange(6.0).reshape(2, 3), "bias": jnp.ones(3)}, "scale": np.float64(2.5)}
    sha = save_params(tmp_path / "p.safetensors", params, {"step": "7", "env_id": "Hopper-v5"})
    assert sha == file_sha256(tmp_path / "p.safetensors")
    back = load_params(tmp_path / "p.safetensors")
    np.testing.assert_array_equal(back["Dense_0"]["kernel"], np.arange(6.0).reshape(2, 3))
    assert back["scale"].dtype == np.float32 and float(back["scale"]) == 2.5
    with safe_open(str(tmp_path / "p.safetensors"), "np") as f:  # still a standard safetensors file
        assert f.metadata() == {"step": "7", "env_id": "Hopper-v5"}
        assert sorted(f.keys()) == ["Dense_0/bias", "Dense_0/kernel", "scale"]


def test_same_weights_and_metadata_give_the_same_bytes(tmp_path: Path) -> None:
    # the header comes from a hash map: without sorting, five keys come out in one order in 120
    params = {f"layer{i}": {"kernel": jnp.full((3, 2), float(i))} for i in range(5)}
    meta = {k: str(v) for v, k in enumerate("abcde")}
    shas = {save_params(tmp_path / f"{i}.safetensors", params, meta) for i in range(12)}
    assert len(shas) == 1


def test_state_round_trip(tmp_path: Path) -> None:
    state = {"step": jnp.int32(3), "moments": (jnp.zeros(4), jnp.arange(4.0))}
    save_state(tmp_path / "s.msgpack", state)
    back = load_state(tmp_path / "s.msgpack", {"step": jnp.int32(0), "moments": (jnp.ones(4), jnp.ones(4))})
    assert int(back["step"]) == 3
    np.testing.assert_array_equal(back["moments"][1], np.arange(4.0))


def test_atomic_writes_follow_the_umask(tmp_path: Path) -> None:
    import os
    import stat

    from raorl.checkpoint import atomic_write_bytes

    old = os.umask(0o022)
    try:
        atomic_write_bytes(tmp_path / "shared.json", b"{}")
        os.umask(0o077)
        atomic_write_bytes(tmp_path / "private.json", b"{}")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "shared.json").stat().st_mode) == 0o644  # readable by colleagues, as open() does
    assert stat.S_IMODE((tmp_path / "private.json").stat().st_mode) == 0o600
