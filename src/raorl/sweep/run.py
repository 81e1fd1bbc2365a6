"""Running a sweep: every trial that is not complete, here one after another or on Ray Tune; rerun to resume."""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from raorl.checkpoint import atomic_write_bytes
from raorl.runs.lock import RunBusy
from raorl.sweep.grid import expand_grid, select_trials
from raorl.sweep.ray_backend import run_on_ray
from raorl.sweep.spec import SPEC_FILE, SweepSpec, spec_record
from raorl.sweep.status import ERROR_FILE, TrialStatus, format_status, sweep_status, trial_dir
from raorl.sweep.trial import Log, first_line, run_trial
from raorl.train import check_until


@dataclass
class SweepResult:
    """What one call of run_sweep did."""

    out_dir: Path
    """The sweep's output directory (absolute)."""
    status: list[TrialStatus]
    """Status of every trial after the call."""
    ran: list[str] = field(default_factory=list)
    """Trials this call worked on (trained, resumed or evaluated)."""
    skipped: list[str] = field(default_factory=list)
    """Trials already complete before the call."""
    failed: dict[str, str] = field(default_factory=dict)
    """Trials that raised, with the first line of the error."""


def run_sweep(spec: SweepSpec, out_dir: str | Path, address: str | None = None, max_concurrent: int | None = None,
              backend: Literal["ray", "local"] = "ray", log: Log = print, only: Iterable[str] = (),
              until: int | None = None) -> SweepResult:
    """Run every trial of ``spec`` that is not complete in ``out_dir``; rerun the same call to resume.

    ``only`` (shell patterns of trial names) restricts this call to the matching trials, run in the
    order of the patterns, e.g. to finish the pairs of one dataset first when a machine is available
    for only a few hours.

    ``backend="ray"`` runs trials on Ray Tune, one CPU each, on this machine or on the cluster at
    ``address`` (then ``out_dir`` and dataset files must be on storage every node sees);
    ``max_concurrent`` caps the trials running at once. ``backend="local"`` runs them
    one after another in this process. A failing trial does not stop the others; its traceback is
    in ``OUT/trials/<name>/ERROR`` and the next call retries it. ``until`` stops every trial's training at that
    many updates, resumable (:func:`raorl.train.train`): a budget fixed in stages.
    """
    out_dir = Path(out_dir).resolve()
    trials = expand_grid(spec)
    for trial in trials:  # before any trial starts: a trial's own refusal would only be logged as its failure
        check_until(until, trial.train.eval_every)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out_dir / SPEC_FILE, (json.dumps(spec_record(spec), indent=1) + "\n").encode())
    before = sweep_status(trials, out_dir)
    for line in [f"sweep {spec.name}: {len(trials)} trials in {out_dir}", *format_status(before)]:
        log(line)
    # longest first (the adversary roughly 1.5x the cost): the last trials to finish are the short ones
    done = {s.name for s in before if s.state == "done"}
    pending = [t for t in select_trials(trials, only) if t.name not in done]
    todo = pending if only else sorted(pending, key=lambda t: not t.train.adversary)
    result = SweepResult(out_dir, before, ran=[t.name for t in todo],
                         skipped=[s.name for s in before if s.state == "done"])
    if backend == "local":
        for i, trial in enumerate(todo, 1):
            try:
                marker = run_trial(trial, out_dir, log, until=until)
                log(f"[{i}/{len(todo)}] {'done' if marker is not None else 'stopped'} {trial.name}")
            except RunBusy as err:  # another sweep on this directory has it: not a failure
                log(f"[{i}/{len(todo)}] skipped {trial.name}: {err}")
            except Exception as err:  # one bad trial must not cost the others
                result.failed[trial.name] = first_line(err)
                log(f"[{i}/{len(todo)}] FAILED {trial.name}: {first_line(err)} "
                    f"(traceback in {trial_dir(out_dir, trial.name) / ERROR_FILE})")
    elif backend == "ray":
        if todo:
            result.failed.update(run_on_ray(todo, out_dir, address, max_concurrent, log, until))
    else:
        raise ValueError(f"unknown backend {backend!r}; known: ray, local")
    result.status = sweep_status(trials, out_dir)
    return result
