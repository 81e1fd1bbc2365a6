"""Exported actors run with numpy alone (and onnxruntime) and match the JAX actor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from raorl.export import NumpyActor, export_run
from raorl.train import TrainConfig, load_run, train


@pytest.mark.parametrize("algo", ["rebrac", "td3bc", "iql"])
def test_npz_export_matches_jax(algo: str, hopper_hdf5: Path, tmp_path: Path) -> None:
    cfg = TrainConfig(dataset=str(hopper_hdf5), algo=algo, out=tmp_path / "run", steps=30, eval_every=30,
                      eval_episodes=1, batch_size=32, set=("hidden_dims=[32,32]",))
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
