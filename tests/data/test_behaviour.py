"""raorl.data.behaviour: SAC learns on a fixed batch, a tiny run checkpoints and resumes, finish marks it final."""

from __future__ import annotations

import json
from pathlib import Path

import jax
import minari
import numpy as np
import pytest

from raorl.checkpoint import file_sha256
from raorl.data.behaviour import SACConfig, finish_behaviour, init_sac, sac_update_chunk, train_behaviour
from raorl.data.build import build_dataset, load_manifest, packaged_checkpoints

OBS, ACT = 11, 3


def test_sac_losses_decrease_on_a_fixed_batch() -> None:
    cfg = SACConfig(hidden_dims=(32, 32), batch_size=64)
    rng = np.random.default_rng(0)
    batches = {
        "obs": rng.standard_normal((50, 64, OBS), dtype=np.float32),
        "act": rng.uniform(-1, 1, (50, 64, ACT)).astype(np.float32),
        "rew": rng.standard_normal((50, 64), dtype=np.float32),
        "next_obs": rng.standard_normal((50, 64, OBS), dtype=np.float32),
        "done": np.zeros((50, 64), np.float32),
    }
    state = init_sac(jax.random.PRNGKey(0), OBS, ACT, cfg)
    history = []
    for _ in range(8):
        state, metrics = sac_update_chunk(state, batches, ACT, cfg)
        history.append({k: float(v) for k, v in metrics.items()})
    # the critics fit the (slowly moving) targets; the actor climbs the critics' Q
    assert history[-1]["critic_loss"] < 0.5 * history[0]["critic_loss"]
    assert history[-1]["actor_loss"] < history[0]["actor_loss"]
    assert history[-1]["q_mean"] > history[0]["q_mean"]
    # the temperature falls while the policy's entropy is above the target (-act_dim)
    assert history[0]["entropy"] > -ACT and history[-1]["alpha"] < history[0]["alpha"]
    assert all(np.isfinite(v) for row in history for v in row.values())


TINY = SACConfig(task="hopper", total_steps=400, hidden_dims=(16, 16), batch_size=32, warmup_steps=100,
                 update_every=50, checkpoint_every=200, eval_episodes=1, state_every=200, buffer_size=1000)


def test_tiny_run_checkpoints_resumes_and_finishes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    assets, state = tmp_path / "assets", tmp_path / "state"
    lines: list[str] = []
    manifest = train_behaviour(TINY, asset_dir=assets, state_dir=state, log=lines.append)
    assert [c["step"] for c in manifest["checkpoints"]] == [0, 200, 400]
    for c in manifest["checkpoints"]:
        assert c["sha256"] == file_sha256(assets / c["file"]) and np.isfinite(c["normalized_mean"])
    assert json.loads((state / "meta.json").read_text())["step"] == 400
    first = manifest["checkpoints"]

    # a longer run on the same folders continues from the saved state, keeping what was written
    more = train_behaviour(SACConfig(**{**TINY.__dict__, "total_steps": 600}), asset_dir=assets, state_dir=state,
                           log=lines.append)
    assert "resumed Hopper-v5 at step 400 from " + str(state) in lines
    assert [c["step"] for c in more["checkpoints"]] == [0, 200, 400, 600]
    assert more["checkpoints"][:3] == first
    assert more["config"]["total_steps"] == 600 and load_manifest("hopper", assets).complete
    # a finished run names the checkpoints the builds read (what the wheel ships)
    assert more["packaged"] == packaged_checkpoints(load_manifest("hopper", assets))
    assert set(more["packaged"]) <= {c["file"] for c in more["checkpoints"]} and "actor_0000000.safetensors" in more["packaged"]

    # planned longer than it ran, then declared final: datasets built from it say so, and
    # training refuses to go on
    planned = json.loads((assets / "manifest.json").read_text())
    planned["config"]["total_steps"] = 1_000_000
    (assets / "manifest.json").write_text(json.dumps(planned))
    assert not load_manifest("hopper", assets).complete
    with pytest.raises(ValueError, match="give the reason"):
        finish_behaviour("hopper", " ", asset_dir=assets)
    planned.pop("packaged")
    (assets / "manifest.json").write_text(json.dumps(planned))
    finished = finish_behaviour("hopper", "expert target reached", asset_dir=assets)
    assert load_manifest("hopper", assets).complete and finished["packaged"] == more["packaged"]
    with pytest.raises(ValueError, match=r"field finished says training ended at step 600 \(expert target reached\)"):
        train_behaviour(SACConfig(**{**TINY.__dict__, "total_steps": 800}), asset_dir=assets, state_dir=state)
    root = tmp_path / "minari"
    build_dataset("raorl/hopper/random-v0", root=root, progress=False, steps=100, asset_dir=assets)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    meta = minari.load_dataset("raorl/hopper/random-v0").storage.metadata["raorl"]
    meta = json.loads(meta) if isinstance(meta, str) else meta
    assert meta["training_complete"] is True
