"""benchmarks/throughput.py and benchmarks/paper_budget.sh must keep running against the current train loop
(no timing is checked here)."""

from __future__ import annotations

import importlib.util
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "throughput.py"


@pytest.fixture(scope="module")
def throughput() -> ModuleType:
    spec = importlib.util.spec_from_file_location("throughput", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["throughput"] = module  # dataclasses resolve their annotations through sys.modules
    spec.loader.exec_module(module)
    return module


def test_synthetic_data_is_hopper_shaped_with_consistent_successors(throughput: ModuleType) -> None:
    arrays = throughput.synthetic_arrays(2500)
    ds = throughput.synthetic_dataset(arrays)
    assert ds.observations.shape == (2500, 11) and ds.actions.shape == (2500, 3)
    assert ds.episode_ends.tolist() == [1000, 2000, 2500]
    # inside an episode s' is the next row's s and a' the next row's a
    np.testing.assert_array_equal(ds.next_observations[:999], ds.observations[1:1000])
    np.testing.assert_array_equal(ds.next_actions[:999], ds.actions[1:1000])
    assert ds.timeouts.sum() == 3 and ds.terminals.sum() == 0


def test_measure_runs_train_chunk_and_returns_a_positive_rate(throughput: ModuleType) -> None:
    ds = throughput.synthetic_dataset(throughput.synthetic_arrays(500))
    contender = throughput.raorl_contender(ds, "td3bc", batch_size=8, adversary=False, updates=2, count_flops=False)
    (result,) = throughput.measure([contender], repeats=1)
    summary = result.summary()
    assert len(result.wall_s) == 1 and result.wall_s[0] > 0
    assert summary["rate"] > 0 and summary["work"] == 2
    assert summary["library"] == "raorl" and summary["network"] == "actor 2x256, critic 2x256"
    # timed as raorl train calls it: TD3+BC's delayed actor unrolled with period policy_freq = 2
    assert summary["period"] == 2


def test_vmapped_seeds_count_as_seed_updates_and_get_a_ratio_row(throughput: ModuleType) -> None:
    ds = throughput.synthetic_dataset(throughput.synthetic_arrays(500))
    one = throughput.raorl_contender(ds, "iql", batch_size=8, adversary=False, updates=2, count_flops=False)
    three = throughput.raorl_contender(ds, "iql", batch_size=8, adversary=False, updates=2, count_flops=False, seeds=3)
    assert (one.work, three.work, three.seeds) == (2, 6, 3)
    assert three.label == one.label + " x3 seeds"
    results = [m.summary() for m in throughput.measure([one, three], repeats=2)]
    setting = {"info": {"xla_flags": "", "loadavg_start": (0.0,), "loadavg_end": (0.0,)},
               "results": [{"label": "xla matmul 1024x256x256", "library": "xla", "gflops": 1.0, "flops": 1.0, "work": 1,
                            "wall_s": [1.0], "rate": 1.0, "compile_s": 0.0, "cores_busy": 1.0, "network": "-",
                            "period": 1, "seeds": 1, "batch_size": 1024, "algo": "matmul", "adversary": False},
                           *results]}
    text, targets = throughput.report(setting, "1")
    (row,) = [line for line in text.splitlines() if "against 1 seed" in line]
    ratios = [(6 / b) / (2 / a) for a, b in zip(results[0]["wall_s"], results[1]["wall_s"])]
    assert row == (f"| iql b8 x3 seeds: seed-updates/s against 1 seed | {statistics.median(ratios):.2f} | "
                   f"{min(ratios):.2f}-{max(ratios):.2f} |")
    assert targets == []


def test_rorl_contenders_are_named_by_ensemble_size_and_set_against_rebrac(throughput: ModuleType) -> None:
    ds = throughput.synthetic_dataset(throughput.synthetic_arrays(500))
    rorl = throughput.raorl_contender(ds, "rorl", batch_size=8, adversary=False, updates=2, count_flops=False,
                                      num_critics=2)
    assert (rorl.label, rorl.algo, rorl.period) == ("raorl rorl-2 b8", "rorl-2", 1)
    assert rorl.network.endswith("x2 critics")

    def row(label: str, algo: str, walls: list[float]) -> dict:
        # measured rows as Measurement.summary() writes them (not timed here: the report's arithmetic is checked)
        return {"label": label, "library": "raorl", "algo": algo, "batch_size": 8, "adversary": False, "seeds": 1,
                "network": "-", "work": 2, "flops": None, "period": 1, "wall_s": walls, "cpu_s": walls,
                "batch_s": [], "rate": 2 / walls[0], "compile_s": 0.0, "cores_busy": 1.0}

    setting = {"info": {"xla_flags": "", "loadavg_start": (0.0,), "loadavg_end": (0.0,)},
               "results": [{"label": "xla matmul 1024x256x256", "library": "xla", "gflops": 1.0, "flops": 1.0, "work": 1,
                            "wall_s": [1.0], "rate": 1.0, "compile_s": 0.0, "cores_busy": 1.0, "network": "-",
                            "period": 1, "seeds": 1, "batch_size": 1024, "algo": "matmul", "adversary": False},
                           row("raorl rebrac b8", "rebrac", [0.1, 0.1]), row("raorl rorl-2 b8", "rorl-2", [2.0, 4.0])]}
    text, _ = throughput.report(setting, "1")
    (line,) = [ln for ln in text.splitlines() if "ReBRAC's" in ln]
    # per-round ratios (2/2.0)/(2/0.1) = 0.05 and (2/4.0)/(2/0.1) = 0.025: median 0.0375
    assert line == "| rorl-2 b8: updates/s / ReBRAC's | 0.04 | 0.03-0.05 |"


def test_quick_config_shrinks_the_run_and_bad_sizes_are_rejected(throughput: ModuleType) -> None:
    quick = throughput.BenchConfig(quick=True).effective()
    assert (quick.repeats, quick.updates, quick.batch_sizes, quick.threads) == (2, 6, (256,), ("all",))
    with pytest.raises(ValueError, match="field updates: .*greater than or equal to 1"):
        throughput.BenchConfig(updates=0)
    with pytest.raises(ValueError, match="field algos: .*at least 1"):
        throughput.BenchConfig(algos=())


def test_paper_budget_script_runs_end_to_end_on_a_tiny_budget(hopper_hdf5: Path, tmp_path: Path) -> None:
    """benchmarks/paper_budget.sh (the paper's budget, meant for a GPU) with its budget shrunk by STEPS and
    EVAL_EVERY and RAORL_ALLOW_CPU=1: both trials (RAORL and ReBRAC, 4 vmapped seeds) finish and the report
    is written; a rerun skips them."""
    script = SCRIPT.parent / "paper_budget.sh"
    out = tmp_path / "pb"
    env = {**os.environ, "STEPS": "10", "EVAL_EVERY": "10", "RAORL_ALLOW_CPU": "1", "PYTHON": sys.executable}
    run = subprocess.run(["bash", str(script), str(hopper_hdf5), str(out)], env=env, capture_output=True, text=True,
                         timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    dones = sorted((out / "trials").glob("*/DONE"))
    assert [d.parent.name.split("__")[2] for d in dones] == ["base", "raorl"]
    for done in dones:
        marker = json.loads(done.read_text())
        assert marker["step"] == 10 and marker["seeds"] == [0, 1, 2, 3] and marker["train"]["batch_size"] == 1024
    assert (out / "report" / "report.md").is_file()
    again = subprocess.run(["bash", str(script), str(hopper_hdf5), str(out)], env=env, capture_output=True, text=True,
                           timeout=900)
    assert again.returncode == 0 and "2/2 trials done" in again.stdout
    # without a GPU and without RAORL_ALLOW_CPU the script refuses, naming the way out
    del env["RAORL_ALLOW_CPU"]
    refused = subprocess.run(["bash", str(script), str(hopper_hdf5), str(tmp_path / "no")], env=env,
                             capture_output=True, text=True, timeout=300)
    assert refused.returncode == 1 and "RAORL_ALLOW_CPU=1" in refused.stderr


@pytest.mark.slow  # RORL-10 at its published size: 7.5 min here (one core shared with a training run)
def test_paper_budget_script_runs_rorl_on_a_tiny_budget(hopper_hdf5: Path, tmp_path: Path) -> None:
    """RORL=1 adds RORL-2 and RORL-10 (4 vmapped seeds, batch 256, RORL_STEPS updates) beside the paper's trials."""
    script = SCRIPT.parent / "paper_budget.sh"
    out = tmp_path / "pb"
    env = {**os.environ, "STEPS": "10", "EVAL_EVERY": "10", "RAORL_ALLOW_CPU": "1", "PYTHON": sys.executable,
           "RORL": "1", "RORL_STEPS": "2"}
    run = subprocess.run(["bash", str(script), str(hopper_hdf5), str(out)], env=env, capture_output=True, text=True,
                         timeout=1800)
    assert run.returncode == 0, run.stderr[-2000:]
    dones = sorted((out / "trials").glob("*/DONE"))
    assert [d.parent.name.split("__")[1:3] for d in dones] == [["rebrac", "base"], ["rebrac", "raorl"],
                                                                 ["rorl", "base"], ["rorl", "base"]]
    for done in dones:
        marker = json.loads(done.read_text())
        rorl = marker["train"]["algo"] == "rorl"
        assert marker["step"] == (2 if rorl else 10) and marker["seeds"] == [0, 1, 2, 3]
        assert marker["train"]["batch_size"] == (256 if rorl else 1024)
        if rorl:
            assert marker["train"]["adversary"] is False
    assert sorted(d.parent.name.split("__")[3] for d in dones if "__rorl__" in str(d)) == ["n10", "n2"]
    assert (out / "report" / "report.md").is_file()
