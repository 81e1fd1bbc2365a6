"""Sweeps: spec loading and its errors, grid expansion, trial markers, interrupted and resumed runs."""

from __future__ import annotations

import dataclasses
import fcntl
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import pytest
import tqdm.auto

from raorl.report import load_run_result, make_report
from raorl.report.compute import run_time
from raorl.sweep import (
    LOCK_FILE,
    SINGLE_THREAD_XLA_FLAGS,
    SweepArgs,
    RunBusy,
    TrialStatus,
    expand_grid,
    format_status,
    load_sweep_spec,
    lock_holder,
    run_sweep,
    run_sweep_cli,
    run_trial,
    seed_groups,
    select_trials,
    spec_record,
    sweep_status,
    trial_dir,
    run_lock,
    trial_status,
)
from raorl.train import TrainingDiverged

TINY_NET = '["hidden_dims=[32,32]"]'


def write_spec(tmp_path: Path, body: str, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


def tiny_spec(tmp_path: Path, dataset: Path, steps: int = 200) -> Path:
    """Two one-seed trials of a few hundred updates on small networks, each followed by a two-point
    robustness sweep. The trials differ only in their seed, so the second reuses the first's compilation."""
    return write_spec(tmp_path, f"""
        name: unit
        steps: {steps}
        batch_size: 32
        seeds: 2
        seeds_per_trial: 1
        eval_every: 100
        eval_episodes: 1
        set: {TINY_NET}
        grids:
          - datasets: ["{dataset}"]
            algorithms: [rebrac]
            adversary: [false]
        robustness:
          - datasets: ["{dataset}"]
            adversary: [false]
            attack: min_q
            eps: [0.0, 0.05]
            attack_steps: 1
            episodes: 1
            max_episode_steps: 20
    """)


# --------------------------------------------------------------------------- expansion


def test_grid_expansion_counts_and_names(tmp_path: Path) -> None:
    spec = load_sweep_spec(write_spec(tmp_path, """
        name: grid
        steps: 1000
        seeds: 3
        grids:
          - datasets: [raorl/hopper/medium-v0, hopper-medium-expert-v2]
            algorithms: [rebrac, iql]
            adversary: [true, false]
            eps: [0.03, 0.05]
            alpha: [0.8, 0.9]
    """))
    trials = expand_grid(spec)
    # per dataset and algorithm: 2 eps x 2 alpha with the adversary, one base trial without
    assert len(trials) == 2 * 2 * (2 * 2 + 1)
    names = [t.name for t in trials]
    assert "hopper-medium-v0__rebrac__raorl_eps0.05_alpha0.9__s0-2" in names
    assert "hopper-medium-expert-v2__iql__base__s0-2" in names
    base = [t for t in trials if not t.train.adversary]
    assert len(base) == 4 and all(t.train.eps is None and t.train.alpha is None for t in base)
    assert all(t.train.seeds == 3 and t.train.seed == 0 and t.train.steps == 1000 for t in trials)
    assert len(set(names)) == len(names)


def test_a_grid_sets_its_radius_unit_and_budget(tmp_path: Path) -> None:
    spec = load_sweep_spec(write_spec(tmp_path, """
        name: radius
        steps: 1000
        seeds: 1
        grids:
          - datasets: [raorl/hopper/medium-v0]
            algorithms: [rebrac]
            adversary: [true, false]
            eps: [0.03]
            eps_unit: state_std
            steps: 3000
          - datasets: [raorl/hopper/medium-v0]
            algorithms: [rebrac]
            eps: [0.03]
    """))
    trials = {t.name: t.train for t in expand_grid(spec)}
    std = trials["hopper-medium-v0__rebrac__raorl_eps0.03std__s0"]
    assert (std.eps, std.eps_unit, std.steps) == (0.03, "state_std", 3000)
    assert trials["hopper-medium-v0__rebrac__base__s0"].eps_unit is None  # the base has no radius
    paper = trials["hopper-medium-v0__rebrac__raorl_eps0.03__s0"]
    assert (paper.eps_unit, paper.steps) == (None, 1000)  # the spec's budget and the paper's unit


def test_seeds_per_trial_splits_seeds(tmp_path: Path) -> None:
    path = write_spec(tmp_path, """
        name: split
        steps: 10
        seeds: 3
        seed: 5
        seeds_per_trial: 2
        grids: [{datasets: [raorl/walker2d/medium-v0], algorithms: [td3bc], adversary: [false]}]
    """)
    trials = expand_grid(load_sweep_spec(path))
    assert [(t.name, t.train.seed, t.train.seeds) for t in trials] == [
        ("walker2d-medium-v0__td3bc__base__s5-6", 5, 2), ("walker2d-medium-v0__td3bc__base__s7", 7, 1)]


def test_a_grid_raises_its_seeds_without_renaming_the_others(tmp_path: Path) -> None:
    spec = load_sweep_spec(write_spec(tmp_path, """
        name: more_seeds
        steps: 10
        seeds: 3
        seeds_per_trial: 1
        grids:
          - datasets: [raorl/hopper/medium-v0]
            algorithms: [rebrac]
            adversary: [false]
          - datasets: [raorl/walker2d/medium-v0]
            algorithms: [rebrac]
            adversary: [false]
            seeds: 5
    """))
    names = [t.name for t in expand_grid(spec)]
    assert names == [*(f"hopper-medium-v0__rebrac__base__s{s}" for s in range(3)),
                     *(f"walker2d-medium-v0__rebrac__base__s{s}" for s in range(5))]
    assert seed_groups(spec, spec.grids[1]) == [(s, 1) for s in range(5)]
    assert seed_groups(spec) == [(0, 1), (1, 1), (2, 1)]


def test_shipped_cpu_protocol() -> None:
    spec = load_sweep_spec("cpu_protocol")
    trials = expand_grid(spec)
    count = {}
    for t in trials:
        key = (t.train.algo, t.train.adversary)
        count[key] = count.get(key, 0) + 1
    assert count == {("rebrac", True): 27, ("rebrac", False): 27, ("iql", True): 9, ("iql", False): 9,
                     ("td3bc", False): 9}
    # one budget for every method, one trial per seed (0, 1, 2), per-dataset adversary defaults
    assert {(t.train.steps, t.train.batch_size, t.train.seeds) for t in trials} == {(60_000, 256, 1)}
    assert sorted({t.train.seed for t in trials}) == [0, 1, 2]
    assert all(t.train.eps is None and t.train.alpha is None for t in trials)
    robust = [t for t in trials if t.robustness]
    assert sorted(t.name for t in robust) == sorted(
        f"{task}-medium-expert-v0__rebrac__{v}__s{seed}" for task in ("halfcheetah", "hopper", "walker2d")
        for v in ("raorl", "base") for seed in range(3))
    assert {(r.attack, r.dynamics) for r in robust[0].robustness} == {("min_q", None), (None, "mass"),
                                                                      (None, "friction")}
    assert [t.name for t in expand_grid(load_sweep_spec("tiny"))] == [
        "hopper-medium-small-v0__rebrac__raorl__s0", "hopper-medium-small-v0__rebrac__base__s0"]


def test_shipped_robustness_keys_match_the_committed_trials() -> None:
    """A finished trial records the keys of the robustness sweeps it ran; a change to how a sweep is
    declared must keep those keys, or every committed trial would be evaluated again."""
    repo = Path(__file__).resolve().parents[2]
    done = repo / "results" / "cpu_protocol" / "trials" / "hopper-medium-expert-v0__rebrac__raorl__s0" / "DONE"
    if not done.is_file():
        pytest.skip(f"{done} is not in this checkout")
    spec = load_sweep_spec("cpu_protocol")
    assert [r.key for r in spec.robustness] == json.loads(done.read_text())["robustness"]


def test_spec_file_reads_back_as_the_same_spec(tmp_path: Path) -> None:
    spec = load_sweep_spec("cpu_protocol_v2")
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(spec_record(spec)))
    assert load_sweep_spec(path) == spec
    # the shared budget is a TrainConfig, with TrainConfig's rules
    assert (spec.train.steps, spec.train.seeds, spec.train.batch_size) == (60_000, 5, 256)


def test_committed_spec_file_gives_the_shipped_trials() -> None:
    """A sweep's sweep.json, written by an older version, must still expand to the same trials."""
    committed = Path(__file__).resolve().parents[2] / "results" / "cpu_protocol" / "sweep.json"
    if not committed.is_file():
        pytest.skip(f"{committed} is not in this checkout")
    old, shipped = expand_grid(load_sweep_spec(committed)), expand_grid(load_sweep_spec("cpu_protocol"))
    assert [(t.name, t.train, t.robustness) for t in old] == [(t.name, t.train, t.robustness) for t in shipped]


def test_rorl_cpu_spec_trains_rorl_2_as_published() -> None:
    trials = expand_grid(load_sweep_spec("rorl_cpu"))
    assert [t.name for t in trials] == [f"hopper-medium-expert-v0__rorl__base__n2__s{k}" for k in range(3)]
    for t in trials:
        assert (t.train.algo, t.train.adversary, t.train.set, t.train.steps, t.train.batch_size, t.train.profile) == (
            "rorl", False, ("num_critics=2",), 10_000, 256, "d4rl-1m")
        (sweep,) = t.robustness
        assert sweep.attack == "min_q" and sweep.episodes == 20 and t.train.save_critic


def test_a_grid_sets_its_own_batch_size(tmp_path: Path) -> None:
    spec_file = tmp_path / "b.yaml"
    spec_file.write_text(textwrap.dedent("""
        name: b
        steps: 10
        batch_size: 1024
        grids:
          - {datasets: [raorl/hopper/medium-v0], algorithms: [rebrac]}
          - {datasets: [raorl/hopper/medium-v0], algorithms: [rorl], adversary: [false], batch_size: 256}
    """))
    assert [t.train.batch_size for t in expand_grid(load_sweep_spec(spec_file))] == [1024, 256]


def test_duplicate_trials_need_tags(tmp_path: Path) -> None:
    body = """
        name: dup
        steps: 10
        grids:
          - {{datasets: [raorl/hopper/medium-v0], algorithms: [rebrac], set: ["actor_bc=0.1"]}}
          - {{datasets: [raorl/hopper/medium-v0], algorithms: [rebrac], set: ["actor_bc=0.2"]{tag}}}
    """
    with pytest.raises(ValueError, match=r"grids\[1\] repeats trial hopper-medium-v0__rebrac__raorl__s0.*tag"):
        expand_grid(load_sweep_spec(write_spec(tmp_path, body.format(tag=""))))
    names = [t.name for t in expand_grid(load_sweep_spec(write_spec(tmp_path, body.format(tag=", tag: bc02"))))]
    assert names == ["hopper-medium-v0__rebrac__raorl__s0", "hopper-medium-v0__rebrac__raorl__bc02__s0"]


GOOD = """
name: bad
steps: 10
grids:
  - datasets: [raorl/hopper/medium-v0]
    algorithms: [rebrac]
"""


@pytest.mark.parametrize("body, message", [
    (GOOD.replace("steps: 10", "steps: 10\nstesp: 5"), r"field stesp: unknown field; known: .*steps"),
    (GOOD.replace("name: bad\n", ""), r"field name: required"),
    (GOOD.replace("[rebrac]", "[rebrack]"), r"field grids\[0\]\.algorithms\[0\]: Input should be 'rebrac'"),
    (GOOD.replace("steps: 10", "steps: ten"), r"field steps: Input should be a valid integer \(got 'ten'\)"),
    (GOOD + "    eps: [0.05, 2.0]\n", r"field grids\[0\]\.eps\[1\]: Input should be less than or equal to 1"),
    (GOOD + "    adversary: []\n", r"field grids\[0\]\.adversary: Tuple should have at least 1 item"),
    (GOOD + "    adversary: [true, true]\n", r"field grids\[0\]\.adversary: lists a value twice"),
    (GOOD.replace("steps: 10", "steps: 0"), r"field steps: Input should be greater than or equal to 1 \(got 0\)"),
    (GOOD + "dataset: raorl/hopper/medium-v0\n", r"field dataset: unknown field"),
    (GOOD + "robustness:\n  - {datasets: [x], attack: min_q, dynamics: mass}\n",
     r"field robustness\[0\]: give exactly one of attack or dynamics"),
    (GOOD + "robustness:\n  - {datasets: [x], attack: min_qq}\n", r"field robustness\[0\]\.attack: Input should be"),
    (GOOD + "robustness:\n  - {datasets: [x], attack: min_q, eps: [-0.1]}\n",
     r"field robustness\[0\]\.eps\[0\]: Input should be greater than or equal to 0"),
    ("name: [unclosed\n", r"not valid YAML"),
    ("- a\n- b\n", r"expected a mapping of SweepSpec fields, got list"),
])
def test_spec_loader_rejects_bad_yaml(tmp_path: Path, body: str, message: str) -> None:
    path = write_spec(tmp_path, body)
    with pytest.raises(ValueError, match=message) as err:
        load_sweep_spec(path)
    assert str(path) in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_spec_lists_shipped_ones(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"no such file \(shipped specs: .*cpu_protocol, .*tiny\)"):
        load_sweep_spec(tmp_path / "nope.yaml")


# --------------------------------------------------------------------------- markers and status


def test_status_is_read_from_trial_directories(tmp_path: Path) -> None:
    spec = load_sweep_spec(write_spec(tmp_path, """
        name: st
        steps: 300
        seeds: 1
        grids: [{datasets: [a.hdf5, b.hdf5, c.hdf5, d.hdf5], algorithms: [iql], adversary: [false]}]
    """))
    a, b, c, d = expand_grid(spec)
    out = tmp_path / "out"
    (trial_dir(out, a.name)).mkdir(parents=True)
    (trial_dir(out, a.name) / "DONE").write_text(json.dumps({"step": 300, "scores": [1.0], "train": {},
                                                             "robustness": []}))
    (trial_dir(out, b.name) / "checkpoint").mkdir(parents=True)
    (trial_dir(out, b.name) / "checkpoint" / "meta.json").write_text('{"step": 100}')
    # its last evaluation logged 2 updates/s: 200 updates left are 100 s, shown as ~2 min; a cut last row is skipped
    (trial_dir(out, b.name) / "metrics.jsonl").write_text('{"step": 100, "seed": 0, "updates_per_s": 2.0}\n{"step": 2')
    (trial_dir(out, c.name)).mkdir(parents=True)
    (trial_dir(out, c.name) / "ERROR").write_text("Traceback ...")
    status = sweep_status([a, b, c, d], out)
    assert [(s.state, s.step) for s in status] == [("done", 300), ("partial", 100), ("failed", 0), ("pending", 0)]
    assert format_status(status) == ["1/4 trials done, 1 partial, 1 failed, 1 pending",
                                     f"  partial    {b.name} (step 100/300, 2.0 updates/s at its last evaluation: "
                                     f"~2 min of updates left)", f"  failed     {c.name} (step 0/300)",
                                     f"  pending    {d.name}"]
    assert TrialStatus(b.name, "partial", 0, 300_000, 50.0).left_text().endswith(": ~1.7 h of updates left")
    (trial_dir(out, a.name) / "DONE").write_text("{not json")
    with pytest.raises(ValueError, match=r"a__iql__base__s0/DONE: not JSON"):
        sweep_status([a], out)


def test_only_selects_trials_by_pattern_in_pattern_order(tmp_path: Path) -> None:
    trials = expand_grid(load_sweep_spec("cpu_protocol"))
    names = [t.name for t in select_trials(trials, ["hopper-medium-expert-v0__rebrac__*__s0"])]
    assert names == ["hopper-medium-expert-v0__rebrac__raorl__s0", "hopper-medium-expert-v0__rebrac__base__s0"]
    assert len(select_trials(trials, [])) == len(trials) == 81
    # the patterns set the order; within one pattern, spec order
    two = select_trials(trials, ["*walker2d-medium-v0*s1", "*halfcheetah-medium-v0__rebrac__base__s2", "*walker2d*"])
    assert [t.name for t in two][:3] == ["walker2d-medium-v0__rebrac__raorl__s1", "walker2d-medium-v0__rebrac__base__s1",
                                         "halfcheetah-medium-v0__rebrac__base__s2"]
    # *walker2d*: 3 datasets x ReBRAC on/off + IQL on/off + TD3+BC on medium-expert, 3 seeds each; 1 more
    assert len(two) == (3 * 2 + 2 + 1) * 3 + 1
    with pytest.raises(ValueError, match=r"--only antmaze\* matches no trial"):
        select_trials(trials, ["antmaze*"])


def test_run_lock_is_exclusive_and_shows_as_running(tmp_path: Path) -> None:
    spec = load_sweep_spec(write_spec(tmp_path, """
        name: lk
        steps: 300
        seeds: 1
        grids: [{datasets: [a.hdf5], algorithms: [iql], adversary: [false]}]
    """))
    (a,) = expand_grid(spec)
    out = tmp_path / "out"
    run_dir = trial_dir(out, a.name)
    assert lock_holder(run_dir) is None
    with run_lock(run_dir):
        assert lock_holder(run_dir)["pid"] == os.getpid()
        assert [(s.state, s.step) for s in sweep_status([a], out)] == [("running", 0)]
        assert format_status(sweep_status([a], out))[0] == "0/1 trials done, 1 running"
        # a second open file of the same lock conflicts, as another process's would
        with pytest.raises(RunBusy, match=rf"{a.name}/LOCK: another process \(pid {os.getpid()} "), run_lock(run_dir):
            pass
    assert lock_holder(run_dir) is None
    assert [s.state for s in sweep_status([a], out)] == ["pending"]
    with run_lock(run_dir):  # released: can be taken again
        pass


def test_a_status_probe_of_the_lock_does_not_make_a_starting_trial_busy(tmp_path: Path) -> None:
    run_dir = tmp_path / "trial"
    run_dir.mkdir()
    # what lock_holder does for a moment: take the flock on its own descriptor
    probe = os.open(run_dir / LOCK_FILE, os.O_RDONLY | os.O_CREAT)
    fcntl.flock(probe, fcntl.LOCK_EX | fcntl.LOCK_NB)
    threading.Timer(0.1, os.close, (probe,)).start()
    with run_lock(run_dir):
        assert lock_holder(run_dir)["pid"] == os.getpid()


def test_lock_of_a_killed_process_is_free(tmp_path: Path) -> None:
    run_dir = tmp_path / "trial"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import pathlib, sys, time; from raorl.sweep import run_lock\n"
         "with run_lock(pathlib.Path(sys.argv[1])):\n    print('held', flush=True); time.sleep(600)", str(run_dir)],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        assert lock_holder(run_dir)["pid"] == holder.pid
        with pytest.raises(RunBusy, match=rf"pid {holder.pid}"), run_lock(run_dir):
            pass
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert lock_holder(run_dir) is None  # the kernel dropped the flock with the process
    with run_lock(run_dir):
        assert lock_holder(run_dir)["pid"] == os.getpid()


def test_local_sweep_skips_a_trial_another_process_runs(tmp_path: Path, hopper_hdf5: Path) -> None:
    spec = load_sweep_spec(write_spec(tmp_path, f"""
        name: busy
        steps: 100
        seeds: 1
        grids: [{{datasets: ["{hopper_hdf5}"], algorithms: [rebrac], adversary: [false]}}]
    """))
    out = tmp_path / "out"
    (trial,) = expand_grid(spec)
    lines: list[str] = []
    with run_lock(trial_dir(out, trial.name)):
        result = run_sweep(spec, out, backend="local", log=lines.append)
    assert result.failed == {}
    assert any(line.startswith(f"[1/1] skipped {trial.name}: ") and "is training into" in line for line in lines)
    assert [s.state for s in result.status] == ["running"]  # status was read while the lock was held
    assert not (trial_dir(out, trial.name) / "metrics.jsonl").exists()


def test_only_runs_in_pattern_order_and_skips_done(tmp_path: Path, hopper_hdf5: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    spec = write_spec(tmp_path, f"""
        name: order
        steps: 100
        seeds: 3
        seeds_per_trial: 1
        grids: [{{datasets: ["{hopper_hdf5}"], algorithms: [rebrac], adversary: [true, false]}}]
    """)
    spec = load_sweep_spec(spec)
    out = tmp_path / "out"
    done = trial_dir(out, "hopper-random-tiny__rebrac__base__s1")
    done.mkdir(parents=True)
    (done / "DONE").write_text(json.dumps({"step": 100, "scores": [1.0], "train": {}, "robustness": []}))
    order: list[str] = []
    monkeypatch.setattr("raorl.sweep.run.run_trial", lambda trial, out_dir, log, **_: order.append(trial.name))
    result = run_sweep(spec, out, backend="local", log=lambda _: None, only=["*__s1", "*base__s0"])
    assert order == result.ran == ["hopper-random-tiny__rebrac__raorl__s1", "hopper-random-tiny__rebrac__base__s0"]


def test_done_marker_of_another_config_is_an_error(tmp_path: Path, hopper_hdf5: Path) -> None:
    trial = expand_grid(load_sweep_spec(tiny_spec(tmp_path, hopper_hdf5)))[0]
    run_dir = trial_dir(tmp_path / "out", trial.name)
    run_dir.mkdir(parents=True)
    saved = {**json.loads(json.dumps(dataclasses.asdict(trial.train), default=str)), "steps": 999}
    (run_dir / "DONE").write_text(json.dumps({"step": 999, "scores": [0.0], "train": saved, "robustness": []}))
    with pytest.raises(ValueError, match=r"DONE: field train\.steps is 999 but the spec says 200"):
        run_trial(trial, tmp_path / "out", log=lambda _: None)
    assert (run_dir / "ERROR").exists()


def test_a_diverged_trial_is_not_retried(tmp_path: Path, hopper_hdf5: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    trial = expand_grid(load_sweep_spec(tiny_spec(tmp_path, hopper_hdf5)))[0]
    calls: list[int] = []

    def diverge(cfg, log, progress, hold_lock, until):  # noqa: ANN001, ANN202
        calls.append(1)
        raise TrainingDiverged("non-finite critic_loss between steps 100 and 200")

    monkeypatch.setattr("raorl.sweep.trial.train", diverge)
    with pytest.raises(TrainingDiverged, match="steps 100 and 200"):
        run_trial(trial, tmp_path / "out", log=lambda _: None)
    run_dir = trial_dir(tmp_path / "out", trial.name)
    assert "steps 100 and 200" in (run_dir / "DIVERGED").read_text() and (run_dir / "ERROR").exists()
    assert trial_status(trial, tmp_path / "out").state == "diverged"
    with pytest.raises(TrainingDiverged, match=r"DIVERGED: an earlier attempt diverged .*delete the file to retry"):
        run_trial(trial, tmp_path / "out", log=lambda _: None)
    assert calls == [1]  # the rerun did not train
    (run_dir / "DIVERGED").unlink()
    with pytest.raises(TrainingDiverged):
        run_trial(trial, tmp_path / "out", log=lambda _: None)
    assert calls == [1, 1]


# --------------------------------------------------------------------------- running, interrupting, resuming


def _snapshot(folder: Path) -> dict[str, tuple[int, bytes]]:
    files = (p for p in folder.rglob("*") if p.is_file())
    return {str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.read_bytes()) for p in files}


def test_interrupted_sweep_resumes_only_what_is_missing(tmp_path: Path, hopper_hdf5: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    spec = load_sweep_spec(tiny_spec(tmp_path, hopper_hdf5))
    first, second = expand_grid(spec)
    assert (first.name, second.name) == ("hopper-random-tiny__rebrac__base__s0", "hopper-random-tiny__rebrac__base__s1")
    out = tmp_path / "out"
    real_bar = tqdm.auto.tqdm
    updates = {"n": 0}

    class InterruptingBar(real_bar):  # type: ignore[misc, valid-type]
        """Ctrl-C right after the second trial's first checkpoint (each trial makes two chunks)."""

        def update(self, n: float | None = 1) -> bool | None:
            updates["n"] += 1
            if updates["n"] == 3:
                raise KeyboardInterrupt
            return super().update(n)

    monkeypatch.setattr(tqdm.auto, "tqdm", InterruptingBar)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, out, backend="local", log=lambda _: None)
    monkeypatch.setattr(tqdm.auto, "tqdm", real_bar)

    assert [(s.state, s.step) for s in sweep_status([first, second], out)] == [("done", 200), ("partial", 100)]
    finished = _snapshot(trial_dir(out, first.name))
    assert "DONE" in finished and "agent_seed0.safetensors" in finished
    assert "robustness/results.json" in finished  # evaluated after training, before the next trial

    lines: list[str] = []
    result = run_sweep(spec, out, backend="local", log=lines.append)
    assert result.skipped == [first.name] and result.ran == [second.name] and not result.failed
    assert _snapshot(trial_dir(out, first.name)) == finished  # not rerun, not rewritten
    assert f"resuming {second.name}" in lines
    assert f"{second.name}: resuming {trial_dir(out, second.name)} at step 100" in lines
    assert [s.state for s in result.status] == ["done", "done"]
    rows = [json.loads(r) for r in (trial_dir(out, second.name) / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == [100, 200]
    done = json.loads((trial_dir(out, second.name) / "DONE").read_text())
    assert done["step"] == 200 and done["train"]["seed"] == 1 and len(done["scores"]) == 1
    assert done["worker"]["pid"] == os.getpid()
    # the robustness sweep matches both trials; each evaluates its own seed once
    assert len(done["robustness"]) == 1 and '"attack": "min_q"' in done["robustness"][0]
    assert done["robustness_s"] > 0
    # its compute counts the interval before the resume too
    run = load_run_result(trial_dir(out, second.name))
    assert run_time(run).train_s == pytest.approx(sum(r["wall_s"] for r in rows)) and all(r["wall_s"] > 0 for r in rows)
    for trial, seed in ((first, 0), (second, 1)):
        points = json.loads((trial_dir(out, trial.name) / "robustness" / "results.json").read_text())
        assert sorted(p["eps"] for p in points) == [0.0, 0.05] and {p["seed"] for p in points} == {seed}

    # a third call has nothing left to do
    again = run_sweep(spec, out, backend="local", log=lambda _: None)
    assert again.ran == [] and again.skipped == [first.name, second.name]

    # the report reads the sweep's layout: both one-seed trials pool into one cell of two seeds
    report = make_report(out)[0].read_text()
    assert "Budget: 200 updates, batch 32, 2 seeds." in report
    assert f"## Robustness: {hopper_hdf5}, min_q (first order, 1 step)" in report


@pytest.mark.slow  # 55-70 s on a busy 2-core machine: Ray's start, then a fresh worker imports and compiles
@pytest.mark.filterwarnings("ignore:os.fork:RuntimeWarning")  # Ray starts its daemons with fork+exec
def test_sweep_on_ray_pins_workers_to_one_xla_thread(tmp_path: Path, hopper_hdf5: Path,
                                                     capsys: pytest.CaptureFixture) -> None:
    pytest.importorskip("ray")
    spec_path = write_spec(tmp_path, f"""
        name: ray
        steps: 50
        batch_size: 32
        seeds: 1
        eval_every: 50
        eval_episodes: 1
        set: {TINY_NET}
        grids: [{{datasets: ["{hopper_hdf5}"], algorithms: [rebrac], adversary: [false]}}]
    """)
    lines = run_sweep_cli(SweepArgs(config=str(spec_path), out=tmp_path / "out", max_concurrent=1),
                          log=lambda _: None)
    assert lines[0] == "1/1 trials done"
    done = json.loads((trial_dir(tmp_path / "out", "hopper-random-tiny__rebrac__base__s0") / "DONE").read_text())
    assert done["worker"]["pid"] != os.getpid()
    assert SINGLE_THREAD_XLA_FLAGS in done["worker"]["xla_flags"]
    assert SINGLE_THREAD_XLA_FLAGS not in os.environ.get("XLA_FLAGS", "")


def test_sweep_progress_lines_are_flushed_as_printed(monkeypatch: pytest.MonkeyPatch) -> None:
    # a sweep's log file is read while it runs: each progress line must reach it at once, not when a buffer fills
    from raorl.sweep.cli import print_now

    class Stream(io.StringIO):
        flushed: list[str] = []

        def flush(self) -> None:
            self.flushed.append(self.getvalue())

    stream = Stream()
    monkeypatch.setattr(sys, "stdout", stream)
    print_now("starting t1")
    assert stream.flushed[-1] == "starting t1\n"


def test_until_stops_resumably_and_the_final_evaluation_is_recorded(tmp_path: Path, hopper_hdf5: Path) -> None:
    """A budget fixed in stages: --until stops a trial where an uninterrupted run would be at that step, with no
    DONE; the rerun goes on to the spec's steps, then evaluates the agent files on final_episodes episodes."""
    from raorl.sweep.trial import final_seed

    spec = load_sweep_spec(write_spec(tmp_path, f"""
        name: staged
        steps: 200
        batch_size: 32
        eval_every: 100
        eval_episodes: 1
        final_episodes: 2
        set: {TINY_NET}
        grids: [{{datasets: ["{hopper_hdf5}"], algorithms: [rebrac], adversary: [false]}}]
    """))
    staged, whole = tmp_path / "staged", tmp_path / "whole"
    (trial,) = expand_grid(spec)
    run_sweep(spec, staged, backend="local", log=lambda _: None, until=100)
    status = trial_status(trial, staged)
    assert (status.state, status.step) == ("partial", 100) and not (trial_dir(staged, trial.name) / "DONE").exists()
    with pytest.raises(ValueError, match="until=150: give a positive multiple of eval_every"):
        run_sweep(spec, staged, backend="local", log=lambda _: None, until=150)
    run_sweep(spec, staged, backend="local", log=lambda _: None)
    run_sweep(spec, whole, backend="local", log=lambda _: None)
    rows = [[{k: v for k, v in json.loads(line).items() if k not in ("wall_s", "updates_per_s")}
             for line in (trial_dir(out, trial.name) / "metrics.jsonl").read_text().splitlines()]
            for out in (staged, whole)]
    assert rows[0] == rows[1] and [r["step"] for r in rows[0]] == [100, 200]
    done = json.loads((trial_dir(staged, trial.name) / "DONE").read_text())
    assert done["final"]["episodes"] == 2 and done["final"]["seed"] == final_seed(0) == 2_000_000_000
    assert len(done["final"]["scores"]) == 1 and done["final"]["step"] == 200
    assert trial_status(trial, staged).state == "done"
