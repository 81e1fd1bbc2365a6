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
the threading of this process).
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import fnmatch
import json
import os
import re
import socket
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import pydantic
import tyro
import yaml

from raorl.checkpoint import atomic_write_bytes
from raorl.data.spec import parse as parse_spec
from raorl.robustness_grid import RobustnessGrid

if TYPE_CHECKING:
    from raorl.train import TrainConfig

Log = Callable[[str], None]
Algorithm = Literal["rebrac", "td3bc", "iql"]

SINGLE_THREAD_XLA_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
"""XLA flags of every Ray trial process: one compute thread, so one trial per core."""

PASSED_ENV_VARS = ("MINARI_DATASETS_PATH", "D4RL_DATASET_DIR", "RAORL_CACHE_DIR", "JAX_PLATFORMS", "MUJOCO_GL")
"""Driver environment variables forwarded to Ray workers (where datasets live, which backend)."""

DONE_FILE = "DONE"
SPEC_FILE = "sweep.json"
"""The spec a sweep last ran with, written into its output directory (``raorl report`` reads the grid from it)."""
ERROR_FILE = "ERROR"
LOCK_FILE = "LOCK"
"""flock-ed by the process working on a trial, so that two sweeps started on the same output
directory (e.g. one per core, with overlapping ``--only``) never run the same trial at once."""

# pydantic validates the YAML against these stdlib dataclasses; unknown keys are errors
_STRICT_KEYS = pydantic.ConfigDict(extra="forbid")


@dataclass(frozen=True)
class GridSpec:
    """One cross product of the sweep: datasets x algorithms x adversary x eps x alpha."""

    __pydantic_config__ = _STRICT_KEYS

    datasets: tuple[str, ...]
    """Dataset ids or paths (raorl/hopper/medium-v0, hopper-medium-v2, a .hdf5 file, a Minari id)."""
    algorithms: tuple[Algorithm, ...]
    """Base algorithms."""
    adversary: tuple[bool, ...] = (True,)
    """Train with the relaxed state adversary (true), the base algorithm (false), or both."""
    eps: tuple[float | None, ...] = (None,)
    """Adversary radii (fraction of the mean |s'-s|); null = the per-dataset default of configs/."""
    alpha: tuple[float | None, ...] = (None,)
    """Relaxation weights of the clean target (paper Eq. 7); null = the per-dataset default."""
    set: tuple[str, ...] = ()
    """Algorithm overrides key=value for this grid, after the sweep's own `set`."""
    tag: str = ""
    """Suffix of this grid's trial names; needed when two grids would otherwise give the same names."""

    def __post_init__(self) -> None:
        for name in ("datasets", "algorithms", "adversary", "eps", "alpha"):
            values = getattr(self, name)
            if not values:
                raise ValueError(f"{name} must list at least one value")
            if len(set(values)) != len(values):
                raise ValueError(f"{name} lists a value twice: {list(values)}")
        if any(e is not None and not 0 <= e <= 1 for e in self.eps):
            raise ValueError(f"eps must be in [0, 1] (a fraction of the mean |s'-s|), got {list(self.eps)}")
        if any(a is not None and not 0 <= a <= 1 for a in self.alpha):
            raise ValueError(f"alpha must be in [0, 1], got {list(self.alpha)}")
        if self.tag and not re.fullmatch(r"[A-Za-z0-9._-]+", self.tag):
            raise ValueError(f"tag may hold letters, digits, '.', '_' and '-' only, got {self.tag!r}")


@dataclass(frozen=True)
class RobustnessSpec(RobustnessGrid):
    """One robustness sweep (raorl.robustness.evaluate_robustness) run on matching trials after training.

    Give exactly one of `attack` (swept over `eps`) or `dynamics` (swept over `ratios`).
    """

    __pydantic_config__ = _STRICT_KEYS

    datasets: tuple[str, ...]
    """Datasets (as written in the grids) whose trials are evaluated."""
    algorithms: tuple[Algorithm, ...] = ("rebrac",)
    """Base algorithms whose trials are evaluated."""
    adversary: tuple[bool, ...] = (False, True)
    """Evaluate the trials with the adversary (true), without (false), or both."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.datasets or not self.algorithms or not self.adversary:
            raise ValueError("datasets, algorithms and adversary must each list at least one value")

    @property
    def key(self) -> str:
        """Stable identity of this sweep, recorded in DONE when it has been evaluated."""
        return json.dumps(self.evaluate_kwargs(), sort_keys=True)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: grids of trials sharing one budget, and robustness sweeps run after training."""

    __pydantic_config__ = _STRICT_KEYS

    name: str
    """Name of the sweep (the default output directory is runs/sweeps/<name>)."""
    grids: tuple[GridSpec, ...]
    """Cross products of trials; their union is the sweep."""
    steps: int
    """Gradient updates per seed, the same for every trial."""
    seeds: int = 3
    """Seeds of every configuration."""
    seed: int = 0
    """First seed."""
    seeds_per_trial: int | None = None
    """Seeds trained together (vmapped) in one trial; null = all seeds in one trial (cheapest)."""
    batch_size: int | None = None
    """Minibatch size of every trial; null = each algorithm's default (ReBRAC 1024, TD3+BC and IQL 256)."""
    eval_every: int = 5_000
    """Updates between evaluations (and checkpoints)."""
    eval_episodes: int = 10
    """Episodes per evaluation."""
    set: tuple[str, ...] = ()
    """Algorithm overrides key=value applied to every trial."""
    robustness: tuple[RobustnessSpec, ...] = ()
    """Robustness sweeps to run on matching trials once they are trained."""
    profile: Literal["auto", "d4rl-1m", "cpu-60k"] = "auto"
    """Hyperparameter profile of every trial (raorl.algos.resolve_profile says what auto means)."""
    save_critics: Literal["attacked", "all"] = "attacked"
    """Which trials commit their critic beside the actor: only those a min_q robustness entry covers
    (the attack needs it; a critic is twice an actor's size), or all."""

    def __post_init__(self) -> None:
        if not self.grids:
            raise ValueError("grids must list at least one grid")
        if min(self.steps, self.seeds, self.eval_every, self.eval_episodes) < 1:
            raise ValueError("steps, seeds, eval_every and eval_episodes must all be >= 1")
        if self.seeds_per_trial is not None and self.seeds_per_trial < 1:
            raise ValueError(f"seeds_per_trial must be >= 1 or null, got {self.seeds_per_trial}")
        if self.batch_size is not None and self.batch_size < 1:
            raise ValueError(f"batch_size must be >= 1 or null, got {self.batch_size}")


@dataclass(frozen=True)
class Trial:
    """One training run of the sweep (one run directory), with the robustness sweeps it gets."""

    name: str
    """Directory name under OUT/trials/, readable and deterministic."""
    train: TrainConfig
    """What raorl.train.train runs (out and resume are filled in when it runs)."""
    robustness: tuple[RobustnessSpec, ...] = ()
    """Robustness sweeps evaluated on this trial after training."""


@dataclass(frozen=True)
class TrialStatus:
    """Where one trial stands, read from its directory."""

    name: str
    """Trial name."""
    state: Literal["done", "robustness", "running", "partial", "failed", "pending"]
    """done: trained and evaluated; robustness: trained, robustness missing; running: a live process
    holds its lock; partial: checkpoint at `step`; failed: the last attempt raised (see its
    ERROR file; a rerun retries); pending: not started."""
    step: int
    """Updates done (per seed): from DONE, else from the last checkpoint."""
    steps: int
    """Updates the trial is configured for."""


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


# --------------------------------------------------------------------------- spec loading


def resolve_spec_path(config: str | Path) -> Path:
    """A spec file, or the name of a shipped one (``cpu_protocol`` -> configs/sweeps/cpu_protocol.yaml)."""
    path = Path(config)
    if path.exists():
        return path
    shipped = Path(str(resources.files("raorl") / "configs" / "sweeps" / f"{path.stem}.yaml"))
    if path.suffix in ("", ".yaml") and path.parent == Path(".") and shipped.exists():
        return shipped
    raise FileNotFoundError(f"sweep spec {config}: no such file (shipped specs: {', '.join(shipped_specs())})")


def shipped_specs() -> list[str]:
    """Names of the specs in configs/sweeps/."""
    folder = resources.files("raorl") / "configs" / "sweeps"
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_sweep_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec; errors name the file and the field."""
    path = resolve_spec_path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ValueError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from err
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of sweep fields at the top level, got {type(data).__name__}")
    try:
        return pydantic.TypeAdapter(SweepSpec).validate_python(data)
    except pydantic.ValidationError as err:
        first = err.errors()[0]
        where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in first["loc"]).lstrip(".")
        unknown = first["type"] in ("unexpected_keyword_argument", "extra_forbidden")
        msg = "unknown field" if unknown else first["msg"].removeprefix("Value error, ")
        raise ValueError(f"{path}: field {where or '(top level)'}: {msg}") from None


# --------------------------------------------------------------------------- grid expansion


def variant_tag(adversary: bool, eps: float | None, alpha: float | None) -> str:
    """``base``, ``raorl`` (per-dataset defaults) or e.g. ``raorl_eps0.05_alpha0.9``."""
    if not adversary:
        return "base"
    parts = ["raorl"]
    if eps is not None:
        parts.append(f"eps{eps:g}")
    if alpha is not None:
        parts.append(f"alpha{alpha:g}")
    return "_".join(parts)


def seed_range(first: int, n: int) -> str:
    """The seeds first..first+n-1 as trial names and reports write them: ``3`` or ``0-2``."""
    return f"{first}" if n == 1 else f"{first}-{first + n - 1}"


def seed_groups(spec: SweepSpec) -> list[tuple[int, int]]:
    """(first seed, number of seeds) of each trial of one configuration."""
    per = spec.seeds_per_trial or spec.seeds
    return [(s, min(per, spec.seed + spec.seeds - s)) for s in range(spec.seed, spec.seed + spec.seeds, per)]


def expand_grid(spec: SweepSpec) -> list[Trial]:
    """Every trial of the spec, in spec order; adversary-off trials are not crossed with eps/alpha.

    Names are ``<dataset>__<algo>__<base|raorl[_eps.._alpha..]>[__<tag>]__s<first>[-<last>]``.
    """
    from raorl.train import TrainConfig

    trials: dict[str, Trial] = {}
    for g, grid in enumerate(spec.grids):
        for dataset in grid.datasets:
            for algo in grid.algorithms:
                for adversary in grid.adversary:
                    # the base algorithm has no eps or alpha: one trial, not one per (eps, alpha)
                    pairs = [(e, a) for e in grid.eps for a in grid.alpha] if adversary else [(None, None)]
                    for eps, alpha in pairs:
                        for first, n in seed_groups(spec):
                            seeds = f"s{seed_range(first, n)}"
                            parts = [parse_spec(dataset).slug, algo, variant_tag(adversary, eps, alpha)]
                            name = "__".join([*parts, *([grid.tag] if grid.tag else []), seeds])
                            if name in trials:
                                raise ValueError(f"grids[{g}] repeats trial {name}; give the grids distinct `tag`s")
                            cfg = TrainConfig(
                                dataset=_dataset_ref(dataset), algo=algo, adversary=adversary, alpha=alpha, eps=eps,
                                steps=spec.steps, seeds=n, seed=first, batch_size=spec.batch_size,
                                eval_every=spec.eval_every, eval_episodes=spec.eval_episodes,
                                set=tuple(spec.set) + tuple(grid.set))
                            robust = tuple(r for r in spec.robustness if dataset in r.datasets
                                           and algo in r.algorithms and adversary in r.adversary)
                            attacked = any(r.attack == "min_q" for r in robust)
                            cfg = dataclasses.replace(cfg, save_critic=spec.save_critics == "all" or attacked,
                                                      profile=spec.profile)
                            trials[name] = Trial(name, cfg, robust)
    return list(trials.values())


def _dataset_ref(dataset: str) -> str:
    # Ray runs trials in their own working directories: a relative file path must become absolute
    return str(Path(dataset).resolve()) if Path(dataset).exists() else dataset


# --------------------------------------------------------------------------- trial state


def trial_dir(out_dir: str | Path, name: str) -> Path:
    return Path(out_dir) / "trials" / name


def _train_record(cfg: TrainConfig) -> dict[str, Any]:
    """The TrainConfig as JSON, without the fields that say where and how it runs."""
    record = json.loads(json.dumps(dataclasses.asdict(cfg), default=str))
    return {k: v for k, v in record.items() if k not in ("out", "resume")}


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


def trial_status(trial: Trial, out_dir: str | Path) -> TrialStatus:
    run_dir = trial_dir(out_dir, trial.name)
    steps = trial.train.steps
    marker = read_done(run_dir)
    missing = [] if marker is None else [r for r in trial.robustness if r.key not in marker["robustness"]]
    if marker is not None and not missing:
        return TrialStatus(trial.name, "done", int(marker["step"]), steps)
    meta = run_dir / "checkpoint" / "meta.json"
    step = int(marker["step"]) if marker is not None else (
        int(json.loads(meta.read_text())["step"]) if meta.exists() else 0)
    if lock_holder(run_dir) is not None:
        return TrialStatus(trial.name, "running", step, steps)
    if marker is not None:
        return TrialStatus(trial.name, "robustness", step, steps)
    if (run_dir / ERROR_FILE).exists():
        return TrialStatus(trial.name, "failed", step, steps)
    return TrialStatus(trial.name, "partial" if meta.exists() else "pending", step, steps)


def sweep_status(trials: Iterable[Trial], out_dir: str | Path) -> list[TrialStatus]:
    """Status of every trial, read from the trial directories alone."""
    return [trial_status(t, out_dir) for t in trials]


def format_status(status: list[TrialStatus]) -> list[str]:
    """One summary line, then one line per trial that is not done."""
    states = ("robustness", "running", "partial", "failed", "pending")
    counts = [(state, sum(t.state == state for t in status)) for state in states]
    done = sum(t.state == "done" for t in status)
    lines = [", ".join([f"{done}/{len(status)} trials done", *(f"{n} {state}" for state, n in counts if n)])]
    for t in status:
        if t.state in ("running", "partial", "failed"):
            lines.append(f"  {t.state:10s} {t.name} (step {t.step}/{t.steps})")
        elif t.state != "done":
            lines.append(f"  {t.state:10s} {t.name}")
    return lines


# --------------------------------------------------------------------------- running one trial


class TrialBusy(RuntimeError):
    """Another live process holds the trial's lock."""


def _try_flock(fd: int) -> bool:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def lock_holder(run_dir: Path) -> dict[str, Any] | None:
    """Who holds the trial's lock (pid, host, started_at) if a live process does, else None."""
    path = run_dir / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        if _try_flock(fd):
            return None  # nobody holds it (ours is released when fd closes)
        try:
            return json.loads(path.read_text())
        except ValueError:
            return {"pid": "?", "host": "?"}
    finally:
        os.close(fd)


@contextlib.contextmanager
def trial_lock(run_dir: Path) -> Iterator[None]:
    """Hold RUN_DIR/LOCK (an flock, so the kernel drops it when the process dies: no stale locks)
    while working on the trial, or raise :class:`TrialBusy` at once if another process holds it."""
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / LOCK_FILE
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if not _try_flock(fd):
            holder = lock_holder(run_dir) or {}
            raise TrialBusy(f"{path}: another process (pid {holder.get('pid', '?')} on {holder.get('host', '?')}, "
                            f"since {holder.get('started_at', '?')}) is running this trial")
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "started_at": time.strftime("%Y-%m-%dT%H:%M:%S")}).encode())
        yield
    finally:
        os.close(fd)  # releases the flock; the file stays (unlinking it would race with a new holder)


def run_trial(trial: Trial, out_dir: str | Path, log: Log = print) -> dict[str, Any]:
    """Train (or resume) one trial, then run its missing robustness sweeps; returns its DONE marker.

    A trial whose DONE marker exists is not retrained; its marker must record the same train
    config (a changed spec with an old output directory is an error, not a silent mix). The trial's
    lock is held meanwhile; :class:`TrialBusy` if another live process holds it.
    """
    run_dir = trial_dir(out_dir, trial.name)
    with trial_lock(run_dir):
        return _run_locked_trial(trial, run_dir, log)


def _run_locked_trial(trial: Trial, run_dir: Path, log: Log) -> dict[str, Any]:
    from raorl.train import STATE_FILE, train

    done_path = run_dir / DONE_FILE
    try:
        marker = read_done(run_dir)
        wanted = _train_record(trial.train)
        if marker is not None:
            # a field added to TrainConfig after the trial was trained is absent from its marker: not a change
            changed = [k for k in wanted if k in marker["train"] and marker["train"][k] != wanted[k]]
            if changed:
                raise ValueError(f"{done_path}: field train.{changed[0]} is {marker['train'].get(changed[0])!r} but "
                                 f"the spec says {wanted[changed[0]]!r}; use another output directory")
        else:
            resume = (run_dir / "checkpoint" / STATE_FILE).exists()
            if not resume and (run_dir / "metrics.jsonl").exists():
                # rows appended before the first checkpoint of an interrupted start would be duplicated
                (run_dir / "metrics.jsonl").unlink()
            t0 = time.time()
            cfg = dataclasses.replace(trial.train, out=run_dir, resume=resume)
            log(f"{'resuming' if resume else 'starting'} {trial.name}")
            result = train(cfg, log=lambda msg: log(f"{trial.name}: {msg}"), progress=False)
            marker = {
                "name": trial.name, "step": result.step, "seeds": list(range(cfg.seed, cfg.seed + cfg.seeds)),
                "scores": [float(s) for s in result.scores], "score_mean": float(result.scores.mean()),
                "score_std": float(result.scores.std()), "train": wanted, "robustness": [],
                "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"), "duration_s": round(time.time() - t0, 1),
                "worker": {"pid": os.getpid(), "host": socket.gethostname(),
                           "xla_flags": os.environ.get("XLA_FLAGS", "")},
            }
            _write_marker(done_path, marker)
            log(f"trained {trial.name}: final score {marker['score_mean']:.1f} ± {marker['score_std']:.1f}")
        for spec in trial.robustness:
            if spec.key not in marker["robustness"]:
                _run_robustness(run_dir, spec)
                marker["robustness"].append(spec.key)
                _write_marker(done_path, marker)
                log(f"robustness {trial.name}: {spec.attack or spec.dynamics} done")
    except Exception:
        atomic_write_bytes(run_dir / ERROR_FILE, traceback.format_exc().encode())
        raise
    (run_dir / ERROR_FILE).unlink(missing_ok=True)
    return marker


def _write_marker(path: Path, marker: dict[str, Any]) -> None:
    atomic_write_bytes(path, (json.dumps(marker, indent=1) + "\n").encode())


def _run_robustness(run_dir: Path, spec: RobustnessSpec) -> None:
    """Evaluate every seed of the run; results land in RUN_DIR/robustness/ (resumable point by point)."""
    from raorl import robustness

    agents = robustness.load_agents(run_dir)
    robustness.evaluate_robustness(agents, **spec.evaluate_kwargs(), out_dir=run_dir / "robustness", progress=False)


# --------------------------------------------------------------------------- running a sweep


def select_trials(trials: list[Trial], only: Iterable[str]) -> list[Trial]:
    """The trials whose name matches one of the shell patterns ``only`` (all of them if it is empty),
    ordered by the first pattern each matches, then in spec order: the patterns set the priority."""
    patterns = list(only)
    if not patterns:
        return trials
    rank = {t.name: next((i for i, p in enumerate(patterns) if fnmatch.fnmatchcase(t.name, p)), None) for t in trials}
    chosen = sorted((t for t in trials if rank[t.name] is not None), key=lambda t: rank[t.name])
    if not chosen:
        raise ValueError(f"--only {' '.join(patterns)} matches no trial of the sweep (names look like "
                         f"{trials[0].name}; `raorl sweep SPEC --status` lists them)")
    return chosen


def run_sweep(spec: SweepSpec, out_dir: str | Path, address: str | None = None, max_concurrent: int | None = None,
              backend: Literal["ray", "local"] = "ray", log: Log = print, only: Iterable[str] = ()) -> SweepResult:
    """Run every trial of ``spec`` that is not complete in ``out_dir``; rerun the same call to resume.

    ``only`` (shell patterns of trial names) restricts this call to the matching trials, run in the
    order of the patterns, e.g. to finish the pairs of one dataset first when a machine is lent for
    a few hours.

    ``backend="ray"`` runs trials on Ray Tune, one CPU each, on this machine or on the cluster at
    ``address`` (then ``out_dir`` and dataset files must be on storage every node sees);
    ``max_concurrent`` caps the trials running at once. ``backend="local"`` runs them
    one after another in this process. A failing trial does not stop the others; its traceback is
    in ``OUT/trials/<name>/ERROR`` and the next call retries it.
    """
    out_dir = Path(out_dir).resolve()
    trials = expand_grid(spec)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / SPEC_FILE).write_text(json.dumps(dataclasses.asdict(spec), indent=1) + "\n")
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
                run_trial(trial, out_dir, log)
                log(f"[{i}/{len(todo)}] done {trial.name}")
            except TrialBusy as err:  # another sweep on this directory has it: not a failure
                log(f"[{i}/{len(todo)}] skipped {trial.name}: {err}")
            except Exception as err:  # one bad trial must not cost the others
                result.failed[trial.name] = _first_line(err)
                log(f"[{i}/{len(todo)}] FAILED {trial.name}: {_first_line(err)} "
                    f"(traceback in {trial_dir(out_dir, trial.name) / ERROR_FILE})")
    elif backend == "ray":
        if todo:
            result.failed.update(_run_ray(todo, out_dir, address, max_concurrent, log))
    else:
        raise ValueError(f"unknown backend {backend!r}; known: ray, local")
    result.status = sweep_status(trials, out_dir)
    return result


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return f"{type(err).__name__}: {text.splitlines()[0]}" if text else type(err).__name__


def _ray_trainable(config: dict[str, Any], trials: dict[str, Trial], out_dir: str) -> None:
    """Ray Tune function trainable: one trial per call, in a worker process started with our env."""
    from ray import tune

    marker = run_trial(trials[config["trial"]], out_dir)
    tune.report({"score_mean": marker["score_mean"], "score_std": marker["score_std"], "step": marker["step"]})


def _worker_env() -> dict[str, str]:
    flags = f"{os.environ.get('XLA_FLAGS', '')} {SINGLE_THREAD_XLA_FLAGS}".strip()
    return {"XLA_FLAGS": flags, **{k: os.environ[k] for k in PASSED_ENV_VARS if k in os.environ}}


def _run_ray(trials: list[Trial], out_dir: Path, address: str | None, max_concurrent: int | None,
             log: Log) -> dict[str, str]:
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
            tune.with_parameters(_ray_trainable, trials={t.name: t for t in trials}, out_dir=str(out_dir)), {"cpu": 1})
        tuner = tune.Tuner(
            trainable,
            param_space={"trial": tune.grid_search(names)},
            tune_config=tune.TuneConfig(max_concurrent_trials=max_concurrent, trial_dirname_creator=_tune_dirname),
            run_config=tune.RunConfig(
                name=f"tune-{time.strftime('%Y%m%d-%H%M%S')}", storage_path=str(out_dir / "ray"), verbose=0,
                failure_config=tune.FailureConfig(max_failures=0), callbacks=[Progress()]),
        )
        grid = tuner.fit()
        return {r.config["trial"]: _first_line(r.error) for r in grid if r.error is not None}
    finally:
        ray.shutdown()


def _tune_dirname(trial: Any) -> str:
    return str(trial.config["trial"])


# --------------------------------------------------------------------------- CLI entry point


@dataclass(frozen=True)
class SweepArgs:
    """Run a grid of training (and robustness) trials from a YAML spec on Ray Tune; rerun to resume."""

    config: tyro.conf.Positional[str]
    """Sweep spec: a YAML file, or the name of one shipped in configs/sweeps/ (e.g. cpu_protocol)."""
    out: Path | None = None
    """Output directory; default runs/sweeps/<spec name>."""
    address: str | None = None
    """Address of a running Ray cluster; default: start Ray on this machine."""
    max_concurrent: int | None = None
    """Most trials running at once; default: one per free CPU."""
    backend: Literal["ray", "local"] = "ray"
    """ray: Ray Tune, one CPU per trial; local: one trial after another in this process (no Ray)."""
    status: bool = False
    """Only print which trials are done, partial and pending."""
    only: tuple[str, ...] = ()
    """Run only the trials whose names match these shell patterns (e.g. 'hopper-medium-expert*__s0'), in the patterns' order."""


def run_sweep_cli(args: SweepArgs, log: Log = print) -> list[str]:
    """``raorl sweep``: progress goes to ``log`` while it runs; returns the final lines to print."""
    spec = load_sweep_spec(args.config)
    out = args.out or Path("runs") / "sweeps" / spec.name
    trials = expand_grid(spec)
    if args.status:
        return [f"sweep {spec.name}: {len(trials)} trials in {out}", *format_status(sweep_status(trials, out))]
    result = run_sweep(spec, out, address=args.address, max_concurrent=args.max_concurrent, backend=args.backend,
                       log=log, only=args.only)
    lines = format_status(result.status)
    lines += [f"FAILED {name}: {msg}" for name, msg in result.failed.items()]
    lines.append(f"results: {result.out_dir / 'trials'}; tables: raorl report {result.out_dir}")
    if result.failed:
        raise RuntimeError(f"{len(result.failed)} of {len(trials)} trials failed ({', '.join(result.failed)}); "
                           f"tracebacks in each trial's {ERROR_FILE}; rerun the same command to retry")
    return lines
