"""Grids of training (and robustness) trials from a YAML spec, run on Ray Tune, resumable.

A spec (:class:`SweepSpec`) is a list of grids, each a cross product
``datasets x algorithms x adversary on/off x eps x alpha``, plus a budget shared by every trial
(steps, batch size, seeds, evaluation schedule). The adversary's eps and alpha are crossed only
with ``adversary: true``: the base algorithm ignores them, so it is one trial per dataset and
algorithm. The paper's protocol (Section 5: 9 MuJoCo datasets, RAORL vs ReBRAC, the IQL ablation
of Table 2 left, the robustness analysis of Section 5.3) is ``configs/sweeps/cpu_protocol.yaml``.

Seeds: by default all ``seeds`` of a configuration are trained in one trial, vmapped in one
process (``raorl.train`` batches seeds with ``jax.vmap``), which costs about as much as training
them one after another but compiles once and keeps one core busy instead of ``seeds``.
``seeds_per_trial: 1`` gives one trial per seed instead (more parallelism on a cluster).

Each trial is one ``raorl train`` run directory, ``OUT/trials/<name>/``, with the same layout.
Our own markers, not Ray Tune's experiment state, say what is finished: a trial writes ``DONE``
(JSON: final scores, the train config, the worker that ran it) when training ends, and records
each finished robustness sweep in it. A restarted sweep skips trials whose ``DONE`` is complete,
resumes half-trained trials from their own checkpoint (``TrainConfig(resume=True)``), and starts
the rest; a finished trial's files are never touched again. Several sweep processes may share one
output directory (e.g. one ``--backend local`` process per core): a trial is flock-ed (its ``LOCK``
file) while a process works on it, and the others skip it.

On Ray every trial takes one CPU and its worker process is started with XLA pinned to one thread
(:data:`SINGLE_THREAD_XLA_FLAGS` through Ray's ``runtime_env``, so it is in the environment before
JAX is imported there): two single-threaded trials on two cores do more work than one trial using
both. ``backend="local"`` runs the trials one after another in this process (no Ray; XLA keeps
the threading of this process: one thread when started by the ``raorl`` command, see
:func:`raorl.machine.single_thread_xla`).

The modules, one step each: :mod:`~raorl.sweep.spec` (the YAML), :mod:`~raorl.sweep.grid` (its
trials), :mod:`~raorl.sweep.status` (a trial's directory),
:mod:`~raorl.sweep.trial` (running one), :mod:`~raorl.sweep.run` and :mod:`~raorl.sweep.ray_backend`
(running them all), :mod:`~raorl.sweep.cli` (``raorl sweep``).
"""

from raorl.machine import SINGLE_THREAD_XLA_FLAGS
from raorl.runs.lock import LOCK_FILE, RunBusy, lock_holder, run_lock
from raorl.sweep.cli import SweepArgs, run_sweep_cli
from raorl.sweep.grid import Trial, expand_grid, seed_groups, seed_range, select_trials, variant_tag
from raorl.sweep.ray_backend import PASSED_ENV_VARS
from raorl.sweep.run import SweepResult, run_sweep
from raorl.sweep.spec import (
    SHARED_FIELDS,
    SPEC_FILE,
    GridSpec,
    RobustnessSpec,
    SweepSpec,
    load_sweep_spec,
    resolve_spec_path,
    shipped_specs,
    spec_record,
)
from raorl.sweep.status import DIVERGED_FILE, DONE_FILE, ERROR_FILE, TrialStatus, format_status, read_done, sweep_status, trial_dir, trial_status
from raorl.sweep.trial import run_trial

__all__ = [
    "DIVERGED_FILE", "DONE_FILE", "ERROR_FILE", "LOCK_FILE", "PASSED_ENV_VARS", "SHARED_FIELDS", "SINGLE_THREAD_XLA_FLAGS", "SPEC_FILE",
    "GridSpec", "RobustnessSpec", "SweepArgs", "SweepResult", "SweepSpec", "Trial", "RunBusy", "TrialStatus",
    "expand_grid", "format_status", "load_sweep_spec", "lock_holder", "read_done", "resolve_spec_path", "run_sweep",
    "run_sweep_cli", "run_trial", "seed_groups", "seed_range", "select_trials", "shipped_specs", "spec_record",
    "sweep_status", "trial_dir", "run_lock", "trial_status", "variant_tag",
]
