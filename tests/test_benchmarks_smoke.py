"""benchmarks/throughput.py must keep running against the current train loop (no timing is checked here)."""

from __future__ import annotations

import importlib.util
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


def test_quick_config_shrinks_the_run_and_bad_sizes_are_rejected(throughput: ModuleType) -> None:
    quick = throughput.BenchConfig(quick=True).effective()
    assert (quick.repeats, quick.updates, quick.batch_sizes, quick.threads) == (2, 6, (256,), ("all",))
    with pytest.raises(ValueError, match="--updates"):
        throughput.BenchConfig(updates=0).effective()
