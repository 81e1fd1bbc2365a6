"""Exported actors run with numpy alone (and onnxruntime) and match the JAX actor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from raorl.export import NumpyActor, export_run
from raorl.runs.load import load_run
from raorl.train import TrainConfig, train


@pytest.mark.parametrize("algo", ["rebrac", "td3bc", "iql", "rorl"])
def test_npz_export_matches_jax(algo: str, hopper_hdf5: Path, tmp_path: Path) -> None:
    small = ("num_critics=2", "num_samples=2") if algo == "rorl" else ()
    cfg = TrainConfig(dataset=str(hopper_hdf5), algo=algo, out=tmp_path / "run", steps=30, eval_every=30,
                      eval_episodes=1, batch_size=32, set=("hidden_dims=[32,32]", *small))
    train(cfg, progress=False)
    (path,) = export_run(tmp_path / "run", "npz")
    actor = NumpyActor.load(path)
    run = load_run(tmp_path / "run")
    obs = np.random.default_rng(0).normal(size=(64, 11)).astype(np.float32) * 2
    expected = np.asarray(run.algo.act(run.state(0), obs, run.acfg))
    np.testing.assert_allclose(actor(obs), expected, atol=1e-5)
    assert actor.meta["algo"] == algo

    ort = pytest.importorskip("onnxruntime")
    (onnx_path,) = export_run(tmp_path / "run", "onnx")
    sess = ort.InferenceSession(str(onnx_path))
    (got,) = sess.run(None, {"obs": obs})
    np.testing.assert_allclose(got, expected, atol=1e-5)


def test_numpy_actor_matches_flax_with_layer_norm(tmp_path: Path) -> None:
    import jax

    from raorl.export import actor_layers, save_npz
    from raorl.networks import DeterministicActor

    actor = DeterministicActor(3, (16, 16), layer_norm=True, bias_const=0.1)
    params = actor.init(jax.random.PRNGKey(0), np.zeros((1, 5), np.float32))
    mean, std = np.full(5, 0.5, np.float32), np.full(5, 2.0, np.float32)
    path = save_npz(tmp_path / "a.npz", actor_layers(params), mean, std, meta={"algo": "test"})
    obs = np.random.default_rng(1).normal(size=(8, 5)).astype(np.float32)
    expected = np.asarray(actor.apply(params, (obs - mean) / std))
    np.testing.assert_allclose(NumpyActor.load(path)(obs), expected, atol=1e-5)
