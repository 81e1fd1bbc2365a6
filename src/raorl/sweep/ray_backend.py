"""Ray Tune as a sweep backend: one trial per CPU, each worker process with single-threaded XLA."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from raorl.machine import single_thread_xla
from raorl.sweep.grid import Trial
from raorl.sweep.status import ERROR_FILE
from raorl.sweep.trial import Log, first_line, run_trial

PASSED_ENV_VARS = ("MINARI_DATASETS_PATH", "D4RL_DATASET_DIR", "RAORL_CACHE_DIR", "JAX_PLATFORMS", "MUJOCO_GL")
"""Driver environment variables forwarded to Ray workers (where datasets live, which backend)."""


def _ray_trainable(config: dict[str, Any], trials: dict[str, Trial], out_dir: str, until: int | None) -> None:
    """Ray Tune function trainable: one trial per call, in a worker process started with our env."""
    from ray import tune

    marker = run_trial(trials[config["trial"]], out_dir, until=until)
    if marker is None:  # stopped at `until`: resumable, not done
        tune.report({"step": until})
        return
    tune.report({"score_mean": marker["score_mean"], "score_std": marker["score_std"], "step": marker["step"]})


def _worker_env() -> dict[str, str]:
    flags = single_thread_xla(os.environ.get("XLA_FLAGS", ""), keep_threading=False)
    return {"XLA_FLAGS": flags, **{k: os.environ[k] for k in PASSED_ENV_VARS if k in os.environ}}


def run_on_ray(trials: list[Trial], out_dir: Path, address: str | None, max_concurrent: int | None,
               log: Log, until: int | None = None) -> dict[str, str]:
    """Run ``trials`` as one Tune experiment; returns {name: error} of the trials that failed."""
    import ray
    from ray import tune

    if ray.is_initialized():
        raise RuntimeError("Ray is already initialised in this process; run_sweep must start it itself to give "
                           "the trial workers single-threaded XLA (call ray.shutdown() first)")
    names = [t.name for t in trials]

    class Progress(tune.Callback):
        """One line per finished or failed trial (Tune's own table is switched off)."""

        def __init__(self) -> None:
            self.finished = 0

        def on_trial_complete(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
            self.finished += 1
            log(f"[{self.finished}/{len(names)}] done {trial.config['trial']}")

        def on_trial_error(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
            self.finished += 1
            log(f"[{self.finished}/{len(names)}] FAILED {trial.config['trial']} (traceback in its {ERROR_FILE})")

    # runtime_env env_vars are set when each worker process starts, i.e. before it imports JAX
    ray.init(address=address, runtime_env={"env_vars": _worker_env()}, include_dashboard=False,
             configure_logging=False)
    try:
        trainable = tune.with_resources(
            tune.with_parameters(_ray_trainable, trials={t.name: t for t in trials}, out_dir=str(out_dir),
                                 until=until), {"cpu": 1})
        tuner = tune.Tuner(
            trainable,
            param_space={"trial": tune.grid_search(names)},
            tune_config=tune.TuneConfig(max_concurrent_trials=max_concurrent, trial_dirname_creator=_tune_dirname),
            run_config=tune.RunConfig(
                name=f"tune-{time.strftime('%Y%m%d-%H%M%S')}", storage_path=str(out_dir / "ray"), verbose=0,
                failure_config=tune.FailureConfig(max_failures=0), callbacks=[Progress()]),
        )
        grid = tuner.fit()
        return {r.config["trial"]: first_line(r.error) for r in grid if r.error is not None}
    finally:
        ray.shutdown()


def _tune_dirname(trial: Any) -> str:
    return str(trial.config["trial"])
