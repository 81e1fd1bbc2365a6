"""Run directories and robustness results as the report reads them: what was trained, on what, and its evaluations.

A run directory that is a sweep trial may hold a DONE marker (raorl.sweep.status): :func:`load_run_result` reads
what the report needs of it into :attr:`Run.done`, so that no other part of the report opens the file."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from raorl.algos.sac_n import Config as SacNConfig
from raorl.jsonl import read_rows
from raorl.sweep.status import read_done
from raorl.validation import READS, parse

ENSEMBLE_NAMED = ("sac_n", "rorl")
"""Bases whose label carries the ensemble size (RORL-2, RORL-10)."""
BASE_LABELS = {"rebrac": "ReBRAC", "td3bc": "TD3+BC", "iql": "IQL", "sac_n": "SAC-N", "rorl": "RORL"}


@dataclass(frozen=True)
class Method:
    """What was trained: a base algorithm, with or without the adversary, and its settings."""

    algo: str
    """Base algorithm (rebrac, td3bc, iql, sac_n, rorl)."""
    adversary: bool
    """Trained with the relaxed state adversary."""
    eps: float | None = None
    """Adversary radius given explicitly; None = the per-dataset default."""
    alpha: float | None = None
    """Relaxation weight given explicitly; None = the per-dataset default."""
    overrides: tuple[str, ...] = ()
    """The run's further algorithm overrides (TrainConfig.set)."""
    eps_unit: str | None = None
    """What ``eps`` is a fraction of where given explicitly (TrainConfig.eps_unit); None = the paper's mean |s'-s|."""

    @property
    def base_label(self) -> str:
        """The paper's name: RAORL is ReBRAC + the adversary, others get '+RA'."""
        base = BASE_LABELS.get(self.algo, self.algo)
        if self.algo in ENSEMBLE_NAMED:
            # RORL-2 / RORL-10 as the RAORL paper names them: the size of the critic ensemble
            given = [o.split("=", 1)[1] for o in self.overrides if o.startswith("num_critics=")]
            base = f"{base}-{given[-1] if given else SacNConfig.num_critics}"
        if not self.adversary:
            return base
        return "RAORL" if self.algo == "rebrac" else f"{base}+RA"

    def label(self, with_overrides: bool = False) -> str:
        pairs = (("eps", self.eps), ("alpha", self.alpha)) if self.adversary else ()
        settings = [f"{k}={v:g}" for k, v in pairs if v is not None]
        if self.adversary and self.eps is not None and self.eps_unit == "state_std":
            settings[0] += " std"  # a radius in state std units, not the paper's fraction of mean |s'-s|
        # the ensemble size is in RORL-n's name already
        shown = [o for o in self.overrides if not (self.algo in ENSEMBLE_NAMED and o.startswith("num_critics="))]
        if with_overrides and shown:
            settings.append(" ".join(shown))
        return f"{self.base_label} ({', '.join(settings)})" if settings else self.base_label

    @property
    def base(self) -> Method:
        """The same method without the adversary (the ablation's reference)."""
        return Method(self.algo, False, overrides=self.overrides)


def column_labels(methods: Sequence[Method]) -> dict[Method, str]:
    """Each method's table heading: its plain label, with its further overrides only where another of
    ``methods`` has the same plain label (two IQL columns that differ in a setting), so headings stay short."""
    plain = [m.label() for m in methods]
    return {m: m.label(with_overrides=plain.count(m.label()) > 1) for m in methods}


@dataclass(frozen=True)
class FinalEvaluation:
    """A sweep trial's evaluation of its last checkpoint once training ended (DONE's ``final``, written where the
    spec sets ``final_episodes``: raorl.sweep.trial): where a run has one, it is each seed's score."""

    episodes: int
    """Episodes per seed (CORL's 100 on AntMaze)."""
    step: int
    """The updates of the checkpoint evaluated."""
    scores: dict[int, float]
    """seed -> its normalised score, the mean over the episodes."""


@dataclass(frozen=True)
class Done:
    """What the report reads of a sweep trial's DONE marker: the trial finished, and what it recorded then."""

    duration_s: float | None = None
    """Wall time of the training process that finished it (the part after a resume only)."""
    robustness_s: float | None = None
    """Wall time of its robustness sweeps, where recorded."""
    final: FinalEvaluation | None = None
    """Its final evaluation, where its spec asked for one and it has run."""


@dataclass(frozen=True)
class Run:
    """One run directory, as read from its files."""

    run_dir: Path
    dataset: str
    """Dataset id or path the run was trained on (config.json's dataset)."""
    method: Method
    steps: int
    """Configured updates per seed."""
    batch_size: int
    """Minibatch size the algorithm used."""
    history: tuple[dict[str, Any], ...]
    """metrics.jsonl rows."""
    data_level: float | None = None
    """The training data's own level in normalised-score units (config.json's data.level); None where the run
    predates that record (``raorl upgrade`` adds it) or the data have no reference scores."""
    data_build: tuple[Any, ...] | None = None
    """What else config.json's data record says of the file (transitions, episodes, mean return): runs of one
    dataset id whose records (with ``data_level``) differ trained on different builds of it (docs/datasets.md)."""
    gamma: float | None = None
    """The discount the algorithm used (config.json's algo.gamma)."""
    alpha: float | None = None
    """The adversary's resolved alpha (config.json's algo.adversary.alpha), whether or not it was on."""
    cpu: str | None = None
    """The CPU model it trained on (config.json's versions.cpu); None where the run predates that record."""
    cpu_identity: str | None = None
    """The CPU it trained on as XLA compiles for it (config.json's versions.cpu_identity: model name,
    family/model/stepping, vector width); None where the run predates that record."""
    done: Done | None = None
    """Its DONE marker, for a sweep trial that has finished; None otherwise (a trial still training, or a run of
    ``raorl train`` outside a sweep)."""

    @property
    def by_seed(self) -> dict[int, list[dict[str, Any]]]:
        """seed -> its metrics rows in step order (rows of one step in the file's order)."""
        rows: dict[int, list[dict[str, Any]]] = {}
        for row in sorted(self.history, key=lambda r: int(r["step"])):
            rows.setdefault(int(row["seed"]), []).append(row)
        return rows

    @property
    def training(self) -> bool:
        """No evaluation yet, or some seed's last one comes before the configured updates: the run is still
        training (or was stopped before its end)."""
        last = self.recent(1)
        return not last or any(step < self.steps for step, _ in last.values())

    @property
    def last_rows(self) -> dict[int, dict[str, Any]]:
        """seed -> the metrics row of its last evaluation."""
        return {seed: rows[-1] for seed, rows in self.by_seed.items()}

    def recent(self, k: int) -> dict[int, tuple[int, float]]:
        """seed -> (step of its last training evaluation, mean normalised score of its last ``k`` ones)."""
        return {seed: (int(rows[-1]["step"]), sum(float(r["score_mean"]) for r in rows[-k:]) / len(rows[-k:]))
                for seed, rows in self.by_seed.items()}

    def scored(self) -> dict[int, tuple[int, float, int | None]]:
        """seed -> (step, normalised score, episodes of the final evaluation) of what stands for the seed: its final
        evaluation where the run's DONE holds one (a seed's score by the study's rules), else its last training
        evaluation (episodes None)."""
        final = None if self.done is None else self.done.final
        out: dict[int, tuple[int, float, int | None]] = {}
        for seed, (step, score) in self.recent(1).items():
            if final is not None and seed in final.scores:
                out[seed] = (final.step, final.scores[seed], final.episodes)
            else:
                out[seed] = (step, score, None)
        return out


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err.msg} at line {err.lineno})") from err


@dataclass(frozen=True)
class _TrainRecord:
    """The ``train`` block of a run's config.json, as far as the report reads it."""

    __pydantic_config__ = READS

    algo: str
    adversary: bool
    eps: float | None
    alpha: float | None
    steps: int
    set: tuple[str, ...]
    eps_unit: str | None = None


@dataclass(frozen=True)
class _AdversaryRecord:
    __pydantic_config__ = READS

    alpha: float


@dataclass(frozen=True)
class _AlgoRecord:
    __pydantic_config__ = READS

    batch_size: int
    gamma: float | None = None
    adversary: _AdversaryRecord | None = None


@dataclass(frozen=True)
class _DataRecord:
    __pydantic_config__ = READS

    level: float | None
    transitions: int | None = None
    episodes: int | None = None
    return_mean: float | None = None


@dataclass(frozen=True)
class _VersionsRecord:
    __pydantic_config__ = READS

    cpu: str | None = None
    cpu_identity: str | None = None


@dataclass(frozen=True)
class _RunRecord:
    """What the report needs of a config.json (the file holds much more, which the report ignores)."""

    __pydantic_config__ = READS

    dataset: str
    train: _TrainRecord
    algo: _AlgoRecord
    data: _DataRecord | None = None
    versions: _VersionsRecord | None = None


@dataclass(frozen=True)
class _FinalRecord:
    __pydantic_config__ = READS

    episodes: int
    step: int
    scores: tuple[float, ...]


@dataclass(frozen=True)
class _DoneRecord:
    """What the report needs of a DONE marker (raorl.sweep.trial writes it)."""

    __pydantic_config__ = READS

    seeds: tuple[int, ...] | None = None
    """The trial's agent seeds, in the order of final.scores (markers of every trial have it; hand-written ones
    in tests may not)."""
    duration_s: float | None = None
    robustness_s: float | None = None
    final: _FinalRecord | None = None


def _done(run_dir: Path) -> Done | None:
    """A run directory's DONE marker as :class:`Done`; None where it has none. Errors name the file and field."""
    marker = read_done(run_dir)
    if marker is None:
        return None
    path = str(run_dir / "DONE")
    record = parse(_DoneRecord, marker, path)
    final = None
    if record.final is not None:
        if record.seeds is None or len(record.seeds) != len(record.final.scores):
            raise ValueError(f"{path}: field final.scores: {len(record.final.scores)} scores for the trial's seeds "
                             f"{list(record.seeds or ())}")
        final = FinalEvaluation(record.final.episodes, record.final.step,
                                dict(zip(record.seeds, record.final.scores, strict=True)))
    return Done(record.duration_s, record.robustness_s, final)


@dataclass(frozen=True)
class _MetricsRow:
    __pydantic_config__ = READS

    step: int
    seed: int
    score_mean: float


def load_run_result(run_dir: Path, cfg: dict[str, Any] | None = None) -> Run:
    """Read one run directory's config.json, metrics.jsonl and DONE marker (where it has one); errors name the file
    and field."""
    cfg_path, metrics_path = run_dir / "config.json", run_dir / "metrics.jsonl"
    record = parse(_RunRecord, _read_json(cfg_path) if cfg is None else cfg, str(cfg_path))
    if not metrics_path.exists():
        raise FileNotFoundError(f"{metrics_path}: missing (every run directory has one)")
    rows = []
    # a run still training may have a row cut by its kill: the rows before it are the run's history
    for number, row in read_rows(metrics_path)[0]:
        parse(_MetricsRow, row, f"{metrics_path}:{number}")
        rows.append(row)
    train = record.train
    method = Method(algo=train.algo, adversary=train.adversary, eps=train.eps, alpha=train.alpha,
                    eps_unit=None if train.eps_unit == "state_change" else train.eps_unit, overrides=train.set)
    return Run(run_dir=run_dir, dataset=record.dataset, method=method, steps=train.steps,
               batch_size=record.algo.batch_size, history=tuple(rows),
               data_level=None if record.data is None else record.data.level,
               data_build=None if record.data is None else (record.data.transitions, record.data.episodes,
                                                            record.data.return_mean),
               gamma=record.algo.gamma,
               alpha=None if record.algo.adversary is None else record.algo.adversary.alpha,
               cpu=None if record.versions is None else record.versions.cpu,
               cpu_identity=None if record.versions is None else record.versions.cpu_identity,
               done=_done(run_dir))


def find_runs(results_dir: Path) -> list[Run]:
    """Every run directory (config.json with a metrics.jsonl beside it) under ``results_dir``."""
    runs = []
    for path in sorted(results_dir.rglob("config.json")):
        if not (path.parent / "metrics.jsonl").exists():
            continue
        cfg = _read_json(path)
        if isinstance(cfg, dict) and "train" in cfg:  # other tools' config.json files are not runs
            runs.append(load_run_result(path.parent, cfg))
    return runs


def find_robustness(results_dir: Path, runs: Sequence[Run]) -> list[tuple[Run, Any]]:
    """(run, RobustnessRecord) of every robustness result under ``results_dir``.

    A result file inside a run directory belongs to that run; elsewhere a record is matched to the
    run whose directory has the name of the record's run_dir (so moved directories still match).
    """
    from raorl.robustness import load_results

    folders = sorted({p.parent for name in ("points.jsonl", "results.json") for p in results_dir.rglob(name)})
    by_dir = {r.run_dir.resolve(): r for r in runs}
    by_name = {r.run_dir.name: r for r in runs}
    out = []
    for folder in folders:
        owner = next((by_dir[p] for p in folder.resolve().parents if p in by_dir), None)
        for record in load_results([folder]):
            run = owner or by_name.get(Path(record.run_dir).name)
            if run is not None:
                out.append((run, record))
    return out
