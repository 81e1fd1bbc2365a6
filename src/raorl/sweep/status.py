"""Where each trial stands, read from its directory alone: DONE and ERROR markers, checkpoint, lock."""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from raorl.checkpoint import atomic_write_bytes
from raorl.jsonl import read_rows
from raorl.runs.lock import lock_holder
from raorl.sweep.grid import Trial

DONE_FILE = "DONE"
"""Written when a trial's training ends (JSON: final scores, the train config, the worker that ran it);
each finished robustness sweep is recorded in it."""
DIVERGED_FILE = "DIVERGED"
"""Written when a trial's training diverged (a NaN or infinite loss), with the message. Training resumes from
the last good checkpoint deterministically, so a rerun would diverge again: the sweep refuses the trial
until the file is deleted (after a change that makes the retry worth it)."""
ERROR_FILE = "ERROR"
"""The traceback of a trial's last failed attempt (a rerun retries it)."""


@dataclass(frozen=True)
class TrialStatus:
    """Where one trial stands, read from its directory."""

    name: str
    """Trial name."""
    state: Literal["done", "robustness", "running", "partial", "diverged", "failed", "pending"]
    """done: trained and evaluated; robustness: trained, its final evaluation or a robustness sweep missing; running: a live process
    holds its lock; partial: checkpoint at `step`; diverged: training hit a NaN after `step` (its DIVERGED
    file; a rerun refuses it); failed: the last attempt raised (see its ERROR file; a rerun retries);
    pending: not started."""
    step: int
    """Updates done (per seed): from DONE, else from the last checkpoint."""
    steps: int
    """Updates the trial is configured for."""
    updates_per_s: float | None = None
    """Running and partial trials: the training speed metrics.jsonl logged at the last evaluation (None before it)."""

    def left_text(self) -> str:
        """', 36.1 updates/s at its last evaluation: ~23 min of updates left' (empty without a logged speed): the
        updates only, at that speed; its evaluations and robustness sweeps come on top."""
        if not self.updates_per_s:
            return ""
        minutes = (self.steps - self.step) / self.updates_per_s / 60
        left = f"~{minutes / 60:.1f} h" if minutes >= 90 else f"~{max(1, round(minutes))} min"
        return f", {self.updates_per_s:.1f} updates/s at its last evaluation: {left} of updates left"


def trial_dir(out_dir: str | Path, name: str) -> Path:
    return Path(out_dir) / "trials" / name


def read_done(run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / DONE_FILE
    if not path.exists():
        return None
    try:
        marker = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err.msg}); delete it to retrain the trial") from err
    for key in ("train", "scores", "robustness"):
        if key not in marker:
            raise ValueError(f"{path}: field {key!r} is missing; delete the file to retrain the trial")
    return marker


def write_done(run_dir: Path, marker: dict[str, Any]) -> None:
    """Write a trial's DONE marker atomically (what :func:`read_done` reads)."""
    atomic_write_bytes(run_dir / DONE_FILE, (json.dumps(marker, indent=1) + "\n").encode())


def trial_status(trial: Trial, out_dir: str | Path) -> TrialStatus:
    run_dir = trial_dir(out_dir, trial.name)
    steps = trial.train.steps
    marker = read_done(run_dir)
    missing = [] if marker is None else [r for r in trial.robustness if r.key not in marker["robustness"]]
    if marker is not None and trial.final_episodes is not None and "final" not in marker:
        missing.append("final")
    if marker is not None and not missing:
        return TrialStatus(trial.name, "done", int(marker["step"]), steps)
    meta = run_dir / "checkpoint" / "meta.json"
    step = int(marker["step"]) if marker is not None else (
        int(json.loads(meta.read_text())["step"]) if meta.exists() else 0)
    if lock_holder(run_dir) is not None:
        return TrialStatus(trial.name, "running", step, steps, last_speed(run_dir))
    if marker is not None:
        return TrialStatus(trial.name, "robustness", step, steps)
    if (run_dir / DIVERGED_FILE).exists():
        return TrialStatus(trial.name, "diverged", step, steps)
    if (run_dir / ERROR_FILE).exists():
        return TrialStatus(trial.name, "failed", step, steps)
    if meta.exists():
        return TrialStatus(trial.name, "partial", step, steps, last_speed(run_dir))
    return TrialStatus(trial.name, "pending", step, steps)


def last_speed(run_dir: Path) -> float | None:
    """updates/s of the last row of the run's metrics.jsonl (a row cut short by a kill is skipped), if any."""
    rows, _ = read_rows(run_dir / "metrics.jsonl")
    rate = rows[-1][1].get("updates_per_s") if rows else None
    return float(rate) if isinstance(rate, (int, float)) and rate > 0 else None


def sweep_status(trials: Iterable[Trial], out_dir: str | Path) -> list[TrialStatus]:
    """Status of every trial, read from the trial directories alone."""
    return [trial_status(t, out_dir) for t in trials]


def format_status(status: list[TrialStatus]) -> list[str]:
    """One summary line, then one line per trial that is not done."""
    states = ("robustness", "running", "partial", "diverged", "failed", "pending")
    counts = [(state, sum(t.state == state for t in status)) for state in states]
    done = sum(t.state == "done" for t in status)
    lines = [", ".join([f"{done}/{len(status)} trials done", *(f"{n} {state}" for state, n in counts if n)])]
    for t in status:
        if t.state in ("running", "partial", "diverged", "failed"):
            lines.append(f"  {t.state:10s} {t.name} (step {t.step}/{t.steps}{t.left_text()})")
        elif t.state != "done":
            lines.append(f"  {t.state:10s} {t.name}")
    return lines
