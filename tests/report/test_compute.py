"""The Compute section: run times from metrics.jsonl wall times, older rows' update times, DONE durations."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from raorl.report import find_runs
from raorl.report.compute import compute, run_time, run_times
from raorl.report.progress import progress

ME = "raorl/hopper/medium-expert-v0"


def write_timed_run(root: Path, name: str, algo: str, rows: list[dict], done: dict | None = None,
                    cpu: str | None = None, cpu_identity: str | None = None, steps: int | None = None) -> Path:
    """A one-seed run whose metrics rows carry the given timing fields (steps 100, 200, ...); ``cpu`` and
    ``cpu_identity`` are config.json's versions.cpu and versions.cpu_identity (absent where None); ``steps``
    the configured updates (default: the last row's, a run that has ended)."""
    run = root / "trials" / name
    run.mkdir(parents=True)
    config = {"train": {"dataset": ME, "algo": algo, "adversary": False, "eps": None, "alpha": None,
                        "steps": steps or 100 * len(rows), "seeds": 1, "seed": 0, "set": []},
              "algo": {"batch_size": 256}, "dataset": ME}
    versions = {k: v for k, v in (("cpu", cpu), ("cpu_identity", cpu_identity)) if v is not None}
    if versions:
        config["versions"] = {"jax": "0.10.2", **versions}
    (run / "config.json").write_text(json.dumps(config))
    lines = [{"step": 100 * (i + 1), "seed": 0, "score_mean": 50.0, **timing} for i, timing in enumerate(rows)]
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    if done is not None:
        (run / "DONE").write_text(json.dumps({"train": {}, "scores": [50.0], "robustness": [], **done}))
    return run


@pytest.fixture
def runs(tmp_path: Path) -> list:
    # wall times recorded: 10 + 12 s, the DONE duration (which counts only the part after a resume) is ignored
    write_timed_run(tmp_path, "a", "rebrac", [{"wall_s": 10.0}, {"wall_s": 12.0}], {"duration_s": 5.0, "robustness_s": 90.0})
    # older rows: updates only, 100 / 50 + 100 / 25 = 6 s < the DONE duration of a trial run in one piece
    write_timed_run(tmp_path, "b", "rebrac", [{"updates_per_s": 50.0}, {"updates_per_s": 25.0}], {"duration_s": 10.0})
    # older rows of a resumed trial: 6 s of updates > the 3 s its DONE recorded after the resume
    write_timed_run(tmp_path, "c", "iql", [{"updates_per_s": 50.0}, {"updates_per_s": 25.0}], {"duration_s": 3.0})
    # a run with no timing at all, outside a sweep
    write_timed_run(tmp_path, "d", "iql", [{}, {}])
    return find_runs(tmp_path)


def test_run_time_by_hand(runs: list) -> None:
    times = {run.run_dir.name: run_time(run) for run in runs}
    assert times["a"].train_s == 22.0 and times["a"].robustness_s == 90.0 and times["a"].measured
    assert times["b"].train_s == 10.0 and times["b"].robustness_s is None and not times["b"].measured
    assert times["c"].train_s == pytest.approx(6.0) and not times["c"].measured
    assert times["d"] is None


def test_compute_section(runs: list) -> None:
    text = "\n".join(compute(run_times(runs)))
    hours = (22.0 + 10.0 + 6.0) / 3600
    assert text.startswith("## Compute")
    assert f"3 runs: **{hours:.2f} hours** of training and evaluation and {90 / 3600:.2f} of robustness sweeps" in text
    assert "for the 2 runs written before that field" in text and "1 run without timings left out" in text
    # per method: runs, minutes min / max / mean, hours, robustness hours (runs)
    assert f"| ReBRAC | 2 | {10 / 60:.1f} | {22 / 60:.1f} | {16 / 60:.1f} | {32 / 3600:.2f} | {90 / 3600:.2f} (1) |" in text
    assert f"| IQL | 1 | {6 / 60:.1f} | {6 / 60:.1f} | {6 / 60:.1f} | {6 / 3600:.2f} | - |" in text


def test_rows_per_cpu_where_runs_record_it(tmp_path: Path) -> None:
    write_timed_run(tmp_path, "a", "rebrac", [{"wall_s": 600.0}], {"duration_s": 600.0}, cpu="Intel Xeon")
    write_timed_run(tmp_path, "b", "rebrac", [{"wall_s": 1200.0}], {"duration_s": 1200.0}, cpu="AMD EPYC")
    write_timed_run(tmp_path, "c", "rebrac", [{"wall_s": 1800.0}], {"duration_s": 1800.0})
    text = "\n".join(compute(run_times(find_runs(tmp_path))))
    assert "| method | CPU | runs |" in text and "Rows are per CPU model (config.json `versions.cpu`;" in text
    assert "| ReBRAC | AMD EPYC | 1 | 20.0 | 20.0 | 20.0 | 0.33 | - |" in text
    assert "| ReBRAC | Intel Xeon | 1 | 10.0 | 10.0 | 10.0 | 0.17 | - |" in text
    assert "| ReBRAC | not recorded | 1 | 30.0 | 30.0 | 30.0 | 0.50 | - |" in text


def test_rows_per_cpu_identity_where_runs_record_it(tmp_path: Path) -> None:
    # one model name over two CPU generations: the identity tells them apart; a run with only the name keeps it
    avx512, avx2 = "AMD EPYC | family 25 model 17 stepping 1 | x86_64 avx512f", "AMD EPYC | family 25 model 1 stepping 1 | x86_64 avx2"
    write_timed_run(tmp_path, "a", "rebrac", [{"wall_s": 600.0}], {"duration_s": 600.0}, cpu="AMD EPYC", cpu_identity=avx512)
    write_timed_run(tmp_path, "b", "rebrac", [{"wall_s": 1200.0}], {"duration_s": 1200.0}, cpu="AMD EPYC", cpu_identity=avx2)
    write_timed_run(tmp_path, "c", "rebrac", [{"wall_s": 1800.0}], {"duration_s": 1800.0}, cpu="AMD EPYC")
    text = "\n".join(compute(run_times(find_runs(tmp_path))))
    assert "Rows are per CPU (config.json `versions.cpu_identity`" in text
    # the identity's separators are escaped, so each stays one cell of the table
    cell = {k: v.replace("|", "\\|") for k, v in (("avx512", avx512), ("avx2", avx2))}
    assert f"| ReBRAC | {cell['avx512']} | 1 | 10.0 | 10.0 | 10.0 | 0.17 | - |" in text
    assert f"| ReBRAC | {cell['avx2']} | 1 | 20.0 | 20.0 | 20.0 | 0.33 | - |" in text
    assert "| ReBRAC | AMD EPYC | 1 | 30.0 | 30.0 | 30.0 | 0.50 | - |" in text


def test_a_run_still_training_counts_in_the_hours_not_in_the_minutes_per_run(tmp_path: Path) -> None:
    write_timed_run(tmp_path, "a", "rebrac", [{"wall_s": 600.0}, {"wall_s": 600.0}], {"duration_s": 1200.0})
    write_timed_run(tmp_path, "b", "rebrac", [{"wall_s": 1800.0}, {"wall_s": 1800.0}], {"duration_s": 3600.0})
    write_timed_run(tmp_path, "c", "rebrac", [{"wall_s": 300.0}], steps=200)  # half-way, no DONE yet
    write_timed_run(tmp_path, "d", "iql", [{"wall_s": 60.0}], steps=200)  # a method with no run ended
    text = "\n".join(compute(run_times(find_runs(tmp_path))))
    assert "4 runs: **1.4 hours**" in text and "2 runs still training" in text
    # minutes over the 2 ended runs (20 and 60), hours over all three: (1200 + 3600 + 300) / 3600
    assert f"| ReBRAC | 2 (+1 training) | 20.0 | 60.0 | 40.0 | {5100 / 3600:.2f} | - |" in text
    assert f"| IQL | 0 (+1 training) | - | - | - | {60 / 3600:.2f} | - |" in text


def test_a_run_started_with_no_evaluation_yet_is_training_not_a_zero_minute_run(tmp_path: Path) -> None:
    write_timed_run(tmp_path, "a", "rebrac", [{"wall_s": 600.0}, {"wall_s": 600.0}], {"duration_s": 1200.0})
    write_timed_run(tmp_path, "b", "rebrac", [], steps=200)  # its process started, metrics.jsonl still empty
    text = "\n".join(compute(run_times(find_runs(tmp_path))))
    assert "2 runs: **0.33 hours**" in text and "1 run still training" in text
    assert "| ReBRAC | 1 (+1 training) | 20.0 | 20.0 | 20.0 | 0.33 | - |" in text


def test_no_cpu_column_where_no_run_records_one(runs: list) -> None:
    assert "| method | runs |" in "\n".join(compute(run_times(runs)))


def test_no_section_without_timings(runs: list) -> None:
    assert compute(run_times([r for r in runs if r.run_dir.name == "d"])) == []


def write_progress_sweep(root: Path, seeds: int, adversary: list[bool], robustness: list[dict] | None = None) -> None:
    """A sweep spec of ReBRAC (with and without the adversary, as given) on one dataset at 200 updates, and ReBRAC
    seed 0 finished in 2 x 3600 s."""
    spec = {"name": "unit", "steps": 200, "seeds": seeds, "seeds_per_trial": 1,
            "grids": [{"datasets": [ME], "algorithms": ["rebrac"], "adversary": adversary}],
            **({"robustness": robustness} if robustness else {})}
    (root / "sweep.json").write_text(json.dumps(spec))
    write_timed_run(root, "hopper-medium-expert-v0__rebrac__base__s0", "rebrac",
                    [{"wall_s": 3600.0}, {"wall_s": 3600.0}], {"duration_s": 7200.0, "step": 200})


def test_progress_estimates_the_rest_from_the_finished_trials(tmp_path: Path) -> None:
    write_progress_sweep(tmp_path, 2, [True, False])
    # seed 1 is half-way (a checkpoint at 100 of 200 updates)
    partial = write_timed_run(tmp_path, "hopper-medium-expert-v0__rebrac__base__s1", "rebrac", [{"wall_s": 3000.0}])
    (partial / "checkpoint").mkdir()
    (partial / "checkpoint" / "meta.json").write_text(json.dumps({"step": 100}))
    lines = progress(tmp_path, run_times(find_runs(tmp_path)))
    assert "1 of the 4 trials of sweep `unit` have finished" in lines[2]
    assert lines[-2] == ("At the mean training time of each method's finished trials (Compute), the rest needs about 1.0"
                         " more hours of one process, robustness sweeps not included; not counted: RAORL (no finished"
                         " trial yet).")
    assert progress(tmp_path)[-1] == ""  # without runs, no estimate


def test_progress_says_the_rest_cannot_be_timed_when_only_untimed_methods_are_left(tmp_path: Path) -> None:
    write_progress_sweep(tmp_path, 1, [True, False])
    lines = progress(tmp_path, run_times(find_runs(tmp_path)))
    assert lines[-2] == "The training left cannot be timed yet: it is all of RAORL (no finished trial yet)."


def test_progress_says_only_robustness_is_left_when_every_trial_is_trained(tmp_path: Path) -> None:
    # the one trial is trained (DONE at 200 of 200), its robustness sweep not computed yet
    write_progress_sweep(tmp_path, 1, [False], [{"datasets": [ME], "algorithms": ["rebrac"], "adversary": [False],
                                                 "attack": "random", "eps": [0.0, 0.1], "episodes": 2}])
    lines = progress(tmp_path, run_times(find_runs(tmp_path)))
    assert "0 of the 1 trial of sweep `unit` have finished" in lines[2]
    assert lines[-2] == "Every trial is trained; what is left is robustness sweeps."
