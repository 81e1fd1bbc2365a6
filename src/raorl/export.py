"""Deployable actors: weights plus normalisation in a file that runs with numpy alone.

Every raorl actor's deterministic action is ``tanh(MLP((s - mean) / std))`` (ReBRAC and TD3+BC
by construction, IQL by taking the mean of its squashed Gaussian), so one format serves all: the
Dense layers in order, optional LayerNorm parameters, and the observation statistics.
``NumpyActor`` is the reference runtime; ``onnx`` export writes the same graph with the ``onnx``
package's helpers when it is installed.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
from flax.traverse_util import flatten_dict

LAYER_RE = re.compile(r"Dense_(\d+)$")
NORM_RE = re.compile(r"LayerNorm_(\d+)$")


def actor_layers(params: Any) -> list[dict[str, np.ndarray]]:
    """Ordered list of {'kernel','bias'[, 'scale','ln_bias']} for the actor's MLP."""
    flat = flatten_dict(params)
    dense: dict[int, dict[str, np.ndarray]] = {}
    norms: dict[int, dict[str, np.ndarray]] = {}
    for path, value in flat.items():
        parent, leaf = path[-2], path[-1]
        if m := LAYER_RE.match(parent):
            dense.setdefault(int(m.group(1)), {})[leaf] = np.asarray(value, np.float32)
        elif m := NORM_RE.match(parent):
            norms.setdefault(int(m.group(1)), {})[leaf] = np.asarray(value, np.float32)
    if not dense:
        raise ValueError("no Dense layers found in actor parameters")
    layers = [dense[i] for i in sorted(dense)]
    for i, norm in norms.items():
        layers[i]["ln_scale"], layers[i]["ln_bias"] = norm["scale"], norm["bias"]
    return layers


class NumpyActor:
    """Deterministic policy in numpy: a = max_action * tanh(MLP((obs - mean) / std))."""

    def __init__(self, layers: list[dict[str, np.ndarray]], obs_mean: np.ndarray, obs_std: np.ndarray,
                 max_action: float = 1.0, meta: dict[str, Any] | None = None):
        self.layers, self.obs_mean, self.obs_std = layers, obs_mean, obs_std
        self.max_action = max_action
        self.meta = meta or {}

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = (np.asarray(obs, np.float32) - self.obs_mean) / self.obs_std
        for i, layer in enumerate(self.layers):
            x = x @ layer["kernel"] + layer["bias"]
            if i == len(self.layers) - 1:
                break
            x = np.maximum(x, 0.0)
            if "ln_scale" in layer:  # after the ReLU, as raorl.networks.MLP
                mu = x.mean(-1, keepdims=True)
                var = x.var(-1, keepdims=True)
                x = (x - mu) / np.sqrt(var + 1e-6) * layer["ln_scale"] + layer["ln_bias"]
        # IQL's Gaussian head: the first act_dim outputs are the mean (its log-std is a parameter)
        return self.max_action * np.tanh(x)

    @classmethod
    def load(cls, path: str | Path) -> "NumpyActor":
        with np.load(path, allow_pickle=False) as f:
            n = int(f["n_layers"])
            layers = []
            for i in range(n):
                layer = {k: f[f"layer{i}/{k}"] for k in ("kernel", "bias", "ln_scale", "ln_bias") if f"layer{i}/{k}" in f}
                layers.append(layer)
            meta = json.loads(str(f["meta"]))
            return cls(layers, f["obs_mean"], f["obs_std"], float(f["max_action"]), meta)


def save_npz(path: str | Path, layers: list[dict[str, np.ndarray]], obs_mean: np.ndarray, obs_std: np.ndarray,
             meta: dict[str, Any], max_action: float = 1.0) -> Path:
    path = Path(path)
    arrays = {f"layer{i}/{k}": v for i, layer in enumerate(layers) for k, v in layer.items()}
    np.savez(path, n_layers=len(layers), obs_mean=np.asarray(obs_mean, np.float32),
             obs_std=np.asarray(obs_std, np.float32), max_action=max_action, meta=json.dumps(meta), **arrays)
    return path


def save_onnx(path: str | Path, layers: list[dict[str, np.ndarray]], obs_mean: np.ndarray, obs_std: np.ndarray,
              max_action: float = 1.0) -> Path:
    """The same graph as NumpyActor in ONNX (opset 17, LayerNormalization needs >= 17)."""
    try:
        import onnx
        from onnx import TensorProto, helper, numpy_helper
    except ImportError as e:  # pragma: no cover - depends on the optional package
        raise RuntimeError("ONNX export needs the 'onnx' package: pip install onnx") from e
    obs_dim = layers[0]["kernel"].shape[0]
    act_dim = layers[-1]["kernel"].shape[1]
    inits = [numpy_helper.from_array(np.asarray(obs_mean, np.float32), "obs_mean"),
             numpy_helper.from_array(np.asarray(obs_std, np.float32), "obs_std"),
             numpy_helper.from_array(np.asarray(max_action, np.float32), "max_action")]
    nodes = [helper.make_node("Sub", ["obs", "obs_mean"], ["x_c"]), helper.make_node("Div", ["x_c", "obs_std"], ["h0"])]
    cur = "h0"
    for i, layer in enumerate(layers):
        inits += [numpy_helper.from_array(layer["kernel"], f"W{i}"), numpy_helper.from_array(layer["bias"], f"b{i}")]
        nodes += [helper.make_node("MatMul", [cur, f"W{i}"], [f"m{i}"]), helper.make_node("Add", [f"m{i}", f"b{i}"], [f"z{i}"])]
        cur = f"z{i}"
        if i == len(layers) - 1:
            break
        nodes.append(helper.make_node("Relu", [cur], [f"r{i}"]))
        cur = f"r{i}"
        if "ln_scale" in layer:
            inits += [numpy_helper.from_array(layer["ln_scale"], f"g{i}"), numpy_helper.from_array(layer["ln_bias"], f"beta{i}")]
            nodes.append(helper.make_node("LayerNormalization", [cur, f"g{i}", f"beta{i}"], [f"n{i}"], axis=-1, epsilon=1e-6))
            cur = f"n{i}"
    nodes += [helper.make_node("Tanh", [cur], ["t"]), helper.make_node("Mul", ["t", "max_action"], ["action"])]
    graph = helper.make_graph(
        nodes, "raorl_actor",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", obs_dim])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", act_dim])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return Path(path)


def export_run(run_dir: str | Path, fmt: str = "npz", out: str | Path | None = None) -> list[Path]:
    """Write one deployable actor per seed of a run; returns the files written."""
    from raorl.runs.load import load_run

    run = load_run(run_dir)
    out_dir = Path(out) if out else Path(run_dir) / "export"
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for k, seed in enumerate(run.seeds):
        state = run.state(k)
        layers = actor_layers(run.algo.actor_params(state))
        mean, std = np.asarray(state.obs_mean), np.asarray(state.obs_std)
        meta = {"algo": run.config["train"]["algo"], "dataset": run.config["dataset"], "env_id": run.config["env_id"],
                "seed": seed, "step": run.step, "adversary": run.config["train"]["adversary"]}
        if fmt == "npz":
            written.append(save_npz(out_dir / f"actor_seed{seed}.npz", layers, mean, std, meta))
        elif fmt == "onnx":
            written.append(save_onnx(out_dir / f"actor_seed{seed}.onnx", layers, mean, std))
        else:
            raise ValueError(f"unknown export format {fmt!r}; use npz or onnx")
    return written
