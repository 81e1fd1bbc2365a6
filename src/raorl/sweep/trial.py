"""Running one trial: train (or resume) it under its lock, then its final evaluation and missing robustness sweeps;
DONE records them all."""

from __future__ import annotations

import dataclasses
import os
import socket
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from raorl.checkpoint import atomic_write_bytes
from raorl.runs.evaluate import evaluate_run
from raorl.runs.load import STATE_FILE
from raorl.runs.lock import run_lock
from raorl.runs.record import train_record
from raorl.sweep.grid import Trial
from raorl.sweep.spec import RobustnessSpec
from raorl.sweep.status import DIVERGED_FILE, DONE_FILE, ERROR_FILE, read_done, trial_dir, write_done
from raorl.train import TrainingDiverged, train

Log = Callable[[str], None]


def run_trial(trial: Trial, out_dir: str | Path, log: Log = print, until: int | None = None) -> dict[str, Any] | None:
    """Train (or resume) one trial, then its final evaluation and missing robustness sweeps; returns its DONE marker.

    A trial whose DONE marker exists is not retrained; its marker must record the same train
    config (a changed spec with an old output directory is an error, not a silent mix). The trial's
    lock is held meanwhile; :class:`raorl.runs.lock.RunBusy` if another live process holds it. ``until`` stops
    training at that many updates (:func:`raorl.train.train`), resumable: no DONE then, and None is returned.
    """
    run_dir = trial_dir(out_dir, trial.name)
    with run_lock(run_dir):
        return _run_locked_trial(trial, run_dir, log, until)


def final_seed(first_seed: int) -> int:
    """The reset seed of the first episode of a trial's final evaluation (episode ``i`` gets this + i): apart from
    every training evaluation's (:func:`raorl.runs.evaluate.eval_seed`, first_seed * 1,000,003 + step)."""
    return 2_000_000_000 + 10_000 * first_seed


def _run_locked_trial(trial: Trial, run_dir: Path, log: Log, until: int | None) -> dict[str, Any] | None:
    done_path = run_dir / DONE_FILE
    try:
        marker = read_done(run_dir)
        wanted = train_record(trial.train)
        if marker is not None:
            # a field added to TrainConfig after the trial was trained is absent from its marker: not a change
            changed = [k for k in wanted if k in marker["train"] and marker["train"][k] != wanted[k]]
            if changed:
                raise ValueError(f"{done_path}: field train.{changed[0]} is {marker['train'].get(changed[0])!r} but "
                                 f"the spec says {wanted[changed[0]]!r}; use another output directory")
        else:
            diverged = run_dir / DIVERGED_FILE
            if diverged.exists():
                raise TrainingDiverged(f"{diverged}: an earlier attempt diverged ({diverged.read_text().strip()}); "
                                       "a retry from the same checkpoint would diverge again; delete the file to retry")
            resume = (run_dir / "checkpoint" / STATE_FILE).exists()
            t0 = time.time()
            cfg = dataclasses.replace(trial.train, out=run_dir, resume=resume)
            log(f"{'resuming' if resume else 'starting'} {trial.name}")
            try:
                result = train(cfg, log=lambda msg: log(f"{trial.name}: {msg}"), progress=False, hold_lock=False,
                               until=until)
            except TrainingDiverged as err:
                atomic_write_bytes(diverged, f"{err}\n".encode())
                raise
            if result.step < cfg.steps:
                log(f"stopped {trial.name} at step {result.step} of {cfg.steps} (until {until}); rerun to go on")
                (run_dir / ERROR_FILE).unlink(missing_ok=True)
                return None
            marker = {
                "name": trial.name, "step": result.step, "seeds": list(range(cfg.seed, cfg.seed + cfg.seeds)),
                "scores": [float(s) for s in result.scores], "score_mean": float(result.scores.mean()),
                "score_std": float(result.scores.std()), "train": wanted, "robustness": [],
                "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"), "duration_s": round(time.time() - t0, 1),
                "worker": {"pid": os.getpid(), "host": socket.gethostname(),
                           "xla_flags": os.environ.get("XLA_FLAGS", "")},
            }
            write_done(run_dir, marker)
            log(f"trained {trial.name}: final score {marker['score_mean']:.1f} ± {marker['score_std']:.1f}")
        if trial.final_episodes is not None and "final" not in marker:
            t0 = time.time()
            seed = final_seed(trial.train.seed)
            res = evaluate_run(run_dir, episodes=trial.final_episodes, seed=seed)
            marker["final"] = {"episodes": trial.final_episodes, "seed": seed, "step": res["step"],
                               "scores": res["score_mean"], "score_mean": res["mean_over_seeds"],
                               "wall_s": round(time.time() - t0, 1)}
            write_done(run_dir, marker)
            log(f"final evaluation {trial.name}: {res['mean_over_seeds']:.1f} over {trial.final_episodes} episodes")
        for spec in trial.robustness:
            if spec.key not in marker["robustness"]:
                t0 = time.time()
                _run_robustness(run_dir, spec)
                marker["robustness"].append(spec.key)
                marker["robustness_s"] = round(marker.get("robustness_s", 0.0) + time.time() - t0, 1)
                write_done(run_dir, marker)
                log(f"robustness {trial.name}: {spec.attack or spec.dynamics} done")
    except Exception:
        atomic_write_bytes(run_dir / ERROR_FILE, traceback.format_exc().encode())
        raise
    (run_dir / ERROR_FILE).unlink(missing_ok=True)
    return marker


def _run_robustness(run_dir: Path, spec: RobustnessSpec) -> None:
    """Evaluate every seed of the run; results land in RUN_DIR/robustness/ (resumable point by point)."""
    from raorl import robustness

    agents = robustness.load_agents(run_dir)
    robustness.evaluate_robustness(agents, **spec.evaluate_kwargs(), out_dir=run_dir / "robustness", progress=False)


def first_line(err: BaseException) -> str:
    """An error as a sweep's summary lists a failed trial: its type and the first line of its message."""
    text = str(err).strip()
    return f"{type(err).__name__}: {text.splitlines()[0]}" if text else type(err).__name__
