"""The Adversary strength section on hand-written metrics rows."""

from __future__ import annotations

import json
from pathlib import Path

from raorl.report import find_runs
from raorl.report.strength import adversary_strength

ME = "raorl/hopper/medium-expert-v0"


def write_run(root: Path, name: str, adversary: bool, rows: list[tuple[int, int, float, float]]) -> None:
    """(step, seed, adv_value_drop, q_mean) rows of a ReBRAC run, with or without the adversary."""
    run = root / name
    run.mkdir(parents=True)
    config = {"train": {"dataset": ME, "algo": "rebrac", "adversary": adversary, "eps": None, "alpha": None,
                        "steps": 200, "seeds": 2, "seed": 0, "set": []}, "algo": {"batch_size": 256}, "dataset": ME}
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
    # drop (0.2 + 0.4) / 2 = 0.3, Q (100 + 300) / 2 = 200, 0.3 / 200 = 0.150%; the base run has no row
    assert lines[-2] == f"| {ME} | RAORL | 2 | 0.3 | 200.0 | 0.150% |" and lines[-3].startswith("|---")


def test_no_section_without_adversarial_runs(tmp_path: Path) -> None:
    write_run(tmp_path, "base", False, [(200, 0, 0.0, 100.0)])
    assert adversary_strength(find_runs(tmp_path)) == []
