"""The Adversary strength section on hand-written metrics rows."""

from __future__ import annotations

import json
from pathlib import Path

from raorl.report import find_runs
from raorl.report.strength import adversary_strength

ME = "raorl/hopper/medium-expert-v0"


def write_run(root: Path, name: str, adversary: bool, rows: list[tuple[int, int, float, float]],
              algo: dict | None = None, dataset: str = ME) -> None:
    """(step, seed, adv_value_drop, q_mean) rows of a ReBRAC run, with or without the adversary."""
    run = root / name
    run.mkdir(parents=True)
    config = {"train": {"dataset": dataset, "algo": "rebrac", "adversary": adversary, "eps": None, "alpha": None,
                        "steps": 200, "seeds": 2, "seed": 0, "set": []}, "algo": algo or {"batch_size": 256},
              "dataset": dataset}
    (run / "config.json").write_text(json.dumps(config))
    lines = [{"step": step, "seed": seed, "score_mean": 50.0, "adv_value_drop": drop, "q_mean": q}
             for step, seed, drop, q in rows]
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))


def test_last_evaluation_of_each_seed_averaged(tmp_path: Path) -> None:
    # rows out of order on purpose: the last step of each seed counts, the earlier ones do not
    write_run(tmp_path, "raorl", True, [(200, 0, 0.2, 100.0), (100, 0, 9.0, 9.0), (100, 1, 9.0, 9.0),
                                        (200, 1, 0.4, 300.0)])
    write_run(tmp_path, "base", False, [(200, 0, 0.0, 100.0), (200, 1, 0.0, 300.0)])
    lines = adversary_strength(find_runs(tmp_path))
    assert lines[0] == "## Adversary strength"
    # drop (0.2 + 0.4) / 2 = 0.3, Q (100 + 300) / 2 = 200, 0.3 / 200 = 0.150%; the base run has no row; no
    # gamma or alpha recorded, so no fixed-point column
    assert lines[-2] == f"| {ME} | RAORL | 2 | 0.3 | 200.0 | 0.150% | – |" and lines[-3].startswith("|---")


def test_the_fixed_point_shift_uses_each_runs_gamma_and_alpha(tmp_path: Path) -> None:
    umaze = "raorl/antmaze/umaze-v0"
    write_run(tmp_path, "mujoco", True, [(200, 0, 0.2, 100.0)],
              algo={"batch_size": 256, "gamma": 0.99, "adversary": {"alpha": 0.9}})
    write_run(tmp_path, "antmaze", True, [(200, 0, 0.2, 100.0)], dataset=umaze,
              algo={"batch_size": 256, "gamma": 0.999, "adversary": {"alpha": 0.8}})
    lines = adversary_strength(find_runs(tmp_path))
    # 0.99 * 0.1 / 0.01 = 9.9 times 0.2% = 1.98%; 0.999 * 0.2 / 0.001 = 199.8 times 0.2% = 39.96%
    assert f"| {ME} | RAORL | 1 | 0.2 | 100.0 | 0.200% | 1.98% |" in lines
    assert f"| {umaze} | RAORL | 1 | 0.2 | 100.0 | 0.200% | 39.96% |" in lines


def test_no_section_without_adversarial_runs(tmp_path: Path) -> None:
    write_run(tmp_path, "base", False, [(200, 0, 0.0, 100.0)])
    assert adversary_strength(find_runs(tmp_path)) == []
