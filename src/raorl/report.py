"""The paper's tables and figures, regenerated from result files alone.

Reads every run directory under a results directory (``config.json`` + ``metrics.jsonl``, as
written by ``raorl train`` and by each trial of ``raorl sweep``) and every robustness result file
(``points.jsonl`` / ``results.json`` of :mod:`raorl.robustness`), and writes ``report.md``:

* Table 1 (paper Section 5.1): datasets as rows, methods as columns, the final D4RL-normalised
  score as mean ± std over seeds, where *final* is each seed's last evaluation; the paper's number
  beside each of ours;
* the ablation (Section 5.2, Table 2 left): each base algorithm against itself + the adversary;
* robustness (Section 5.3, Table 2 right, Figure 2): score per attack radius or dynamics ratio;
* claims: whether the paper's three qualitative claims hold in these results, with the numbers;
* progress, for a sweep's output directory: how many of its grid's trials have finished, and which not;

plus a learning-curve figure per dataset and robustness figures. Every table states the budget
(updates, batch size, seeds) read from the runs' configs. Std over seeds is the population std
(ddof = 0), as in CORL's and the paper's reporting.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tyro
from matplotlib.figure import Figure

from raorl.checkpoint import atomic_write_bytes
from raorl.data.registry import LEVELS, LOCAL_TASKS
from raorl.data.spec import parse as parse_spec
from raorl.sweep import SPEC_FILE, expand_grid, load_sweep_spec, seed_range, sweep_status

Cell = tuple[float, float | None]
"""(mean, std) of a score; std None where the paper prints a single number."""

# The paper's Table 1, MuJoCo rows (shared/paper/raorl-paper.md, Section 5.1, Table 1):
# D4RL-normalised score; RAORL's is mean ± std over 4 seeds, the baselines' single numbers are
# those the paper copied from the ReBRAC, S4RL, RAMBO and ATAC papers. (The paper prints a
# "Mujoco Average" of 90.9 for RAORL; the mean of its nine rows is 91.1.)
PAPER_TABLE1: dict[tuple[str, str], dict[str, Cell]] = {
    ("halfcheetah", "medium"): {"RAORL": (66.1, 1.2), "ReBRAC": (65.5, None), "TD3+BC": (42.8, None),
                                "IQL": (47.4, None)},
    ("halfcheetah", "medium-replay"): {"RAORL": (51.0, 0.4), "ReBRAC": (51.0, None), "TD3+BC": (43.3, None),
                                       "IQL": (44.2, None)},
    ("halfcheetah", "medium-expert"): {"RAORL": (107.0, 3.2), "ReBRAC": (101.0, None), "TD3+BC": (97.9, None),
                                       "IQL": (86.7, None)},
    ("hopper", "medium"): {"RAORL": (102.3, 0.4), "ReBRAC": (102.0, None), "TD3+BC": (99.5, None), "IQL": (66.3, None)},
    ("hopper", "medium-replay"): {"RAORL": (100.4, 0.8), "ReBRAC": (98.0, None), "TD3+BC": (31.4, None),
                                  "IQL": (94.7, None)},
    ("hopper", "medium-expert"): {"RAORL": (108.9, 4.2), "ReBRAC": (107.0, None), "TD3+BC": (112.2, None),
                                  "IQL": (109.6, None)},
    ("walker2d", "medium"): {"RAORL": (86.8, 0.5), "ReBRAC": (82.5, None), "TD3+BC": (79.7, None), "IQL": (78.3, None)},
    ("walker2d", "medium-replay"): {"RAORL": (85.0, 6.6), "ReBRAC": (77.3, None), "TD3+BC": (25.2, None),
                                    "IQL": (73.9, None)},
    ("walker2d", "medium-expert"): {"RAORL": (112.2, 0.4), "ReBRAC": (111.6, None), "TD3+BC": (101.1, None),
                                    "IQL": (91.5, None)},
}

# The paper's Table 2 (left), IQL with and without the relaxed state adversary over 3 seeds (same
# file, Section 5.2). The walker2d IQL+RA cell is OCR-damaged in our copy ("1124 ± 0.6"); it is
# 112.4 ± 0.6.
PAPER_IQL_ABLATION: dict[tuple[str, str], dict[str, Cell]] = {
    ("halfcheetah", "medium-expert"): {"IQL": (86.7, None), "IQL+RA": (93.3, 1.5)},
    ("hopper", "medium-expert"): {"IQL": (109.6, None), "IQL+RA": (112.0, 1.9)},
    ("walker2d", "medium-expert"): {"IQL": (91.5, None), "IQL+RA": (112.4, 0.6)},
}

# The paper's Table 2 (right): RAORL's normalised score on hopper-medium-expert under the
# critic-guided attack of radius eps, over 4 seeds (same file, Section 5.3). Our copy lists a
# second "0.05" row (52.1) between 0.05 and 0.075, an extraction artefact; it is left out.
PAPER_ATTACK_DATASET = ("hopper", "medium-expert")
PAPER_ATTACK_RAORL: dict[float, float] = {0.025: 72.1, 0.05: 61.2, 0.075: 53.1, 0.1: 41.7}

BASE_LABELS = {"rebrac": "ReBRAC", "td3bc": "TD3+BC", "iql": "IQL"}
TABLE1_BASES = ("RAORL", "ReBRAC", "TD3+BC", "IQL")
"""Methods of Table 1, in the paper's column order."""
FAMILY_ORDER = tuple(LOCAL_TASKS)
LEVEL_ORDER = ("medium", "medium-replay", "medium-expert", "expert", "random")
DASH = "–"
ATTACK_NAMES = ("random", "min_q", "action_diff")
"""raorl.robustness's observation attacks (the other perturbations are dynamics)."""


@dataclass(frozen=True)
class Method:
    """What was trained: a base algorithm, with or without the adversary, and its settings."""

    algo: str
    """Base algorithm (rebrac, td3bc, iql)."""
    adversary: bool
    """Trained with the relaxed state adversary."""
    eps: float | None = None
    """Adversary radius given explicitly; None = the per-dataset default."""
    alpha: float | None = None
    """Relaxation weight given explicitly; None = the per-dataset default."""
    overrides: tuple[str, ...] = ()
    """The run's further algorithm overrides (TrainConfig.set)."""

    @property
    def base_label(self) -> str:
        """The paper's name: RAORL is ReBRAC + the adversary, others get '+RA'."""
        base = BASE_LABELS.get(self.algo, self.algo)
        if not self.adversary:
            return base
        return "RAORL" if self.algo == "rebrac" else f"{base}+RA"

    def label(self, with_overrides: bool = False) -> str:
        pairs = (("eps", self.eps), ("alpha", self.alpha)) if self.adversary else ()
        settings = [f"{k}={v:g}" for k, v in pairs if v is not None]
        if with_overrides and self.overrides:
            settings.append(" ".join(self.overrides))
        return f"{self.base_label} ({', '.join(settings)})" if settings else self.base_label

    @property
    def base(self) -> Method:
        """The same method without the adversary (the ablation's reference)."""
        return Method(self.algo, False, overrides=self.overrides)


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

    @property
    def final(self) -> dict[int, tuple[int, float]]:
        """seed -> (step, normalised score) of its last evaluation."""
        out: dict[int, tuple[int, float]] = {}
        for row in self.history:
            seed, step = int(row["seed"]), int(row["step"])
            if seed not in out or step >= out[seed][0]:
                out[seed] = (step, float(row["score_mean"]))
        return out


@dataclass(frozen=True)
class ReportArgs:
    """Regenerate the paper's tables and figures (report.md, PNGs) from a sweep's result files."""

    results_dir: tyro.conf.Positional[Path]
    """Directory holding run directories (a sweep's output, or runs/), searched recursively."""
    out: Path | None = None
    """Output directory; default RESULTS_DIR/report."""
    readme: Path | None = None
    """Also rewrite the block between the lines `<!-- raorl report: start -->` and
    `<!-- raorl report: end -->` of this markdown file (e.g. README.md) with the sweep's progress, the
    claims, Table 1, the ablations and the attack tables; the rest of the file is kept."""


def run_report_cli(args: ReportArgs) -> list[str]:
    """``raorl report``: the written files, one per line."""
    return [str(p) for p in make_report(args.results_dir, args.out, readme=args.readme)]


# --------------------------------------------------------------------------- reading results


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err.msg} at line {err.lineno})") from err


def _field(obj: dict[str, Any], dotted: str, path: Path) -> Any:
    value: Any = obj
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            raise ValueError(f"{path}: field {dotted!r} is missing")
        value = value[part]
    return value


def load_run_result(run_dir: Path, cfg: dict[str, Any] | None = None) -> Run:
    """Read one run directory's config.json and metrics.jsonl; errors name the file and field."""
    cfg_path, metrics_path = run_dir / "config.json", run_dir / "metrics.jsonl"
    cfg = _read_json(cfg_path) if cfg is None else cfg
    rows = []
    for number, line in enumerate(metrics_path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as err:
            raise ValueError(f"{metrics_path}:{number}: not a JSON object ({err.msg})") from err
        for key in ("step", "seed", "score_mean"):
            if key not in row:
                raise ValueError(f"{metrics_path}:{number}: field {key!r} is missing")
        rows.append(row)
    eps, alpha = _field(cfg, "train.eps", cfg_path), _field(cfg, "train.alpha", cfg_path)
    method = Method(
        algo=str(_field(cfg, "train.algo", cfg_path)), adversary=bool(_field(cfg, "train.adversary", cfg_path)),
        eps=None if eps is None else float(eps), alpha=None if alpha is None else float(alpha),
        overrides=tuple(_field(cfg, "train.set", cfg_path)),
    )
    return Run(run_dir=run_dir, dataset=str(_field(cfg, "dataset", cfg_path)), method=method,
               steps=int(_field(cfg, "train.steps", cfg_path)),
               batch_size=int(_field(cfg, "algo.batch_size", cfg_path)),
               history=tuple(rows))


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


# --------------------------------------------------------------------------- aggregation


def task_of(dataset: str) -> tuple[str, str] | None:
    """(family, level) of a dataset of the paper's kind (a full MuJoCo level), e.g. raorl/hopper/medium-expert-v0."""
    spec = parse_spec(dataset)
    if spec.family is None or spec.level not in LEVELS or spec.small:
        return None
    return spec.family, spec.level


def _dataset_order(dataset: str) -> tuple[int, int, str]:
    task = task_of(dataset)
    if task is None:
        return (len(FAMILY_ORDER), len(LEVEL_ORDER), dataset)
    family, level = task
    return (FAMILY_ORDER.index(family) if family in FAMILY_ORDER else len(FAMILY_ORDER),
            LEVEL_ORDER.index(level), dataset)


def _method_order(m: Method) -> tuple[int, int, str]:
    names = [*TABLE1_BASES, "IQL+RA", "TD3+BC+RA"]
    base = m.base_label
    tuned = m.eps is not None or m.alpha is not None
    return (names.index(base) if base in names else len(names), int(tuned), m.label(True))


@dataclass(frozen=True)
class Score:
    """Final scores of one (dataset, method) cell, one per seed, over every run of the cell."""

    per_seed: dict[int, float]
    """seed -> normalised score of its last evaluation."""
    complete: bool
    """Every seed reached the configured number of updates."""
    budgets: frozenset[tuple[int, int]]
    """(updates, batch size) of the runs of the cell."""

    @property
    def mean(self) -> float:
        return float(np.mean(list(self.per_seed.values())))

    @property
    def std(self) -> float:
        return float(np.std(list(self.per_seed.values())))


def final_scores(runs: Iterable[Run]) -> dict[tuple[str, Method], Score]:
    """(dataset, method) -> final normalised score of each seed (the last evaluation of the seed)."""
    cells: dict[tuple[str, Method], list[Run]] = {}
    for run in runs:
        cells.setdefault((run.dataset, run.method), []).append(run)
    out = {}
    for key, group in cells.items():
        per_seed: dict[int, float] = {}
        complete = True
        for run in group:
            for seed, (step, score) in run.final.items():
                per_seed[seed] = score
                complete &= step >= run.steps
        if per_seed:
            out[key] = Score(per_seed, complete, frozenset((r.steps, r.batch_size) for r in group))
    return out


def fmt(mean: float, std: float | None) -> str:
    """A table cell: ``102.3 ± 0.4`` (or ``102.3`` without a std)."""
    return f"{mean:.1f}" if std is None else f"{mean:.1f} ± {std:.1f}"


def _cell(score: Score | None) -> str:
    if score is None:
        return DASH
    return fmt(score.mean, score.std) + ("" if score.complete else "*")


def _paper(table: dict[tuple[str, str], dict[str, Cell]], dataset: str, label: str) -> Cell | None:
    task = task_of(dataset)
    return None if task is None else table.get(task, {}).get(label)


def budget_line(scores: Iterable[tuple[Method, Score]]) -> str:
    """The budget of a table's cells: updates, batch size and seeds, read from the run configs."""
    groups: dict[tuple[int, int, int], set[str]] = {}
    for method, score in scores:
        for steps, batch in score.budgets:
            groups.setdefault((steps, batch, len(score.per_seed)), set()).add(method.label())
    if len(groups) == 1:
        (steps, batch, seeds), = groups
        return f"Budget: {steps} updates, batch {batch}, {_count(seeds, 'seed')}."
    parts = [f"{s} updates, batch {b}, {_count(n, 'seed')} ({', '.join(sorted(m))})"
             for (s, b, n), m in sorted(groups.items())]
    return "Budgets differ between cells: " + "; ".join(parts) + "."


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def _paper_column(method: Method) -> dict[tuple[str, str], dict[str, Cell]] | None:
    """The paper table holding this method's numbers (only for the paper's own settings)."""
    if method.eps is not None or method.alpha is not None:
        return None
    if method.base_label in TABLE1_BASES:
        return PAPER_TABLE1
    return PAPER_IQL_ABLATION if method.base_label == "IQL+RA" else None


# --------------------------------------------------------------------------- tables


def table1(scores: dict[tuple[str, Method], Score]) -> list[str]:
    """Table 1: datasets x methods, ours beside the paper's, with an average row."""
    methods = sorted({m for _, m in scores if m.base_label in TABLE1_BASES}, key=_method_order)
    if not methods:
        return []
    datasets = sorted({d for d, m in scores if m in methods}, key=_dataset_order)
    overrides = len({m.overrides for m in methods}) > 1
    header = ["Dataset"]
    for m in methods:
        header += [m.label(overrides)] + ([f"{m.label(overrides)} (paper)"] if _paper_column(m) else [])
    rows, sums = [], {m: ([], []) for m in methods}
    for d in datasets:
        row = [d]
        for m in methods:
            score = scores.get((d, m))
            row.append(_cell(score))
            paper_table = _paper_column(m)
            if paper_table is not None:
                paper = _paper(paper_table, d, m.base_label)
                row.append(DASH if paper is None else fmt(*paper))
                if score is not None and paper is not None:
                    sums[m][1].append(paper[0])
            if score is not None:
                sums[m][0].append(score.mean)
        rows.append(row)
    avg = ["Average"]
    for m in methods:
        ours, paper = sums[m]
        avg.append(f"{np.mean(ours):.1f} ({len(ours)})" if ours else DASH)
        if _paper_column(m):
            avg.append(f"{np.mean(paper):.1f} ({len(paper)})" if paper else DASH)
    rows.append(avg)
    cells = [(m, s) for (_, m), s in scores.items() if m in methods]
    return [
        "## Table 1: final normalised score",
        "",
        f"{budget_line(cells)} Mean ± std over seeds of each seed's last evaluation. The paper: 1M updates, "
        "4 seeds, D4RL's datasets (ours may be built locally, so the paper's numbers are a reference).",
        "",
        *_table(header, rows),
        "",
        "Average: mean over the datasets with a result (their number in brackets); a paper column is averaged "
        "over the datasets where ours has a result. `*`: still training (last evaluation before the configured "
        "updates).",
        "",
    ]


def ablation(scores: dict[tuple[str, Method], Score]) -> list[str]:
    """Table 2 (left), for every base algorithm trained both with and without the adversary."""
    out = []
    methods = {m for _, m in scores}
    with_adv = sorted((m for m in methods if m.adversary and m.base in methods), key=_method_order)
    for m in with_adv:
        base = m.base
        datasets = sorted({d for d, k in scores if k in (m, base)}, key=_dataset_order)
        header = ["Dataset", base.label(), f"{base.label()} (paper)", m.label(), f"{m.label()} (paper)", "Δ (ours)"]
        rows = []
        for d in datasets:
            sb, sa = scores.get((d, base)), scores.get((d, m))
            row = [d, _cell(sb), _paper_fmt(d, base), _cell(sa), _paper_fmt(d, m)]
            row.append(f"{sa.mean - sb.mean:+.1f}" if sa and sb else DASH)
            rows.append(row)
        cells = [(k, s) for (_, k), s in scores.items() if k in (m, base)]
        title = "Table 2 (left)" if m.algo == "iql" else "Ablation"
        out += [f"## {title}: {base.label()} vs {m.label()}", "", f"{budget_line(cells)} Final normalised score, "
                "mean ± std over seeds.", "", *_table(header, rows), ""]
    return out


def _paper_fmt(dataset: str, method: Method) -> str:
    table = _paper_column(method)
    paper = None if table is None else _paper(table, dataset, method.base_label)
    return DASH if paper is None else fmt(*paper)


@dataclass(frozen=True)
class Curve:
    """One method's robustness curve on one dataset: magnitude -> per-seed mean scores."""

    points: dict[float, list[float]]
    """magnitude -> the per-seed mean normalised scores at it."""

    def mean(self, x: float) -> float:
        return float(np.mean(self.points[x]))

    def std(self, x: float) -> float:
        return float(np.std(self.points[x]))


def robustness_curves(pairs: Sequence[tuple[Run, Any]]) -> dict[tuple[str, str], dict[Method, Curve]]:
    """(dataset, sweep label) -> method -> curve, pooling the seeds of every run of the method."""
    acc: dict[tuple[str, str], dict[Method, dict[float, list[float]]]] = {}
    for run, rec in pairs:
        if rec.condition.magnitude is None:
            continue
        per_method = acc.setdefault((run.dataset, rec.condition.label), {})
        per_method.setdefault(run.method, {}).setdefault(float(rec.condition.magnitude), []).append(rec.score_mean)
    return {k: {m: Curve(p) for m, p in v.items()} for k, v in acc.items()}


OFF_NOMINAL = "mean, ratio ≠ 1"
"""First cell of a changed-dynamics table's last row: each method's score averaged over the off-nominal ratios."""


def robustness_tables(pairs: Sequence[tuple[Run, Any]], scores: dict[tuple[str, Method], Score],
                      attacks_only: bool = False) -> list[str]:
    """Table 2 (right) layout: one table per dataset and sweep, rows = magnitude, columns = methods
    (with ``attacks_only``, only the observation attacks, not the changed dynamics). A changed-dynamics
    table ends with each method's mean over the ratios other than 1 (the nominal simulator)."""
    out = []
    episodes = {}
    for run, rec in pairs:
        episodes.setdefault((run.dataset, rec.condition.label), set()).add(rec.episodes)
    ordered = sorted(robustness_curves(pairs).items(), key=lambda kv: (_dataset_order(kv[0][0]), kv[0][1]))
    for (dataset, label), curves in ordered:
        is_attack = label.split()[0] in ATTACK_NAMES
        if attacks_only and not is_attack:
            continue
        methods = sorted(curves, key=_method_order)
        paper_col = label.startswith("min_q") and task_of(dataset) == PAPER_ATTACK_DATASET and any(
            m.base_label == "RAORL" for m in methods)
        header = ["eps" if is_attack else "ratio"]
        header += [m.label() for m in methods] + (["RAORL (paper)"] if paper_col else [])
        xs = sorted({x for c in curves.values() for x in c.points})
        rows = []
        for x in xs:
            row = [f"{x:g}", *(fmt(c.mean(x), c.std(x)) if x in c.points else DASH for c in map(curves.get, methods))]
            if paper_col:
                row.append(fmt(PAPER_ATTACK_RAORL[x], None) if x in PAPER_ATTACK_RAORL else DASH)
            rows.append(row)
        if not is_attack and 1.0 in xs and len(xs) > 1:
            # one number per method for the whole changed-dynamics sweep (the paper's Figure 2 reads this way)
            rows.append([OFF_NOMINAL, *map(_off_nominal, map(curves.get, methods)), *([DASH] if paper_col else [])])
        cells = [(m, scores[(dataset, m)]) for m in methods if (dataset, m) in scores]
        eps_note = f"episodes per point and seed: {', '.join(str(e) for e in sorted(episodes[(dataset, label)]))}"
        out += [f"## Robustness: {dataset}, {label}", "", f"{budget_line(cells) if cells else ''} Normalised score, "
                f"mean ± std over seeds; {eps_note}.".strip(), "", *_table(header, rows), ""]
    return out


def _off_nominal(curve: Curve) -> str:
    """The curve's mean score over its ratios other than 1, formatted; a dash if it has none."""
    off = [curve.mean(x) for x in curve.points if x != 1.0]
    return fmt(float(np.mean(off)), None) if off else DASH


def _drop(curve: Curve) -> tuple[float, float, float] | None:
    """(reference score, mean score over the larger magnitudes, mean drop) of an attack curve."""
    xs = sorted(curve.points)
    if len(xs) < 2:
        return None
    ref = curve.mean(xs[0])
    rest = float(np.mean([curve.mean(x) for x in xs[1:]]))
    return ref, rest, ref - rest


def _paper_settings(methods: Iterable[Method], base_label: str) -> list[Method]:
    """The methods named ``base_label`` at the per-dataset default eps and alpha."""
    return sorted({m for m in methods if m.base_label == base_label and m.eps is None and m.alpha is None},
                  key=_method_order)


def claims(scores: dict[tuple[str, Method], Score], pairs: Sequence[tuple[Run, Any]]) -> list[str]:
    """The paper's qualitative claims, each held / did not hold / not tested, with the numbers."""
    lines = ["## Claims", ""]
    methods = {m for _, m in scores}
    for label, base_label in (("RAORL", "ReBRAC"), ("IQL+RA", "IQL")):
        what = f"{label} >= {base_label} on average over datasets"
        tested = False
        for a in _paper_settings(methods, label):
            b = a.base
            both = sorted(d for d, m in scores if m == a and (d, b) in scores)
            if not both:
                continue
            tested = True
            ma, mb = (float(np.mean([scores[(d, m)].mean for d in both])) for m in (a, b))
            wins = sum(scores[(d, a)].mean >= scores[(d, b)].mean for d in both)
            verdict = "held" if ma >= mb else "did not hold"
            lines.append(f"- {what}: **{verdict}**: {a.label()} {ma:.1f} vs {b.label()} {mb:.1f} (mean over "
                         f"{_count(len(both), 'dataset')}; {a.label()} >= {b.label()} on {wins} of {len(both)}).")
        if not tested:
            lines.append(f"- {what}: not tested (no dataset has both).")
    curves = robustness_curves(pairs)
    attacks = sorted({lab for (_, lab) in curves if lab.split()[0] in ATTACK_NAMES})
    if not attacks:
        lines.append("- RAORL degrades less than ReBRAC under attack: not tested (no attack results).")
    for label in attacks:
        what = f"RAORL degrades less than ReBRAC under the {label} attack"
        drops = []
        for (_, lab), per in curves.items():
            for a in _paper_settings(per, "RAORL") if lab == label else []:
                da, db = _drop(per[a]), _drop(per[a.base]) if a.base in per else None
                if da and db:
                    drops.append((da[2], db[2]))
        if not drops:
            lines.append(f"- {what}: not tested (no dataset has both curves).")
            continue
        da, db = (float(np.mean([d[i] for d in drops])) for i in (0, 1))
        numbers = (f"mean drop from the smallest radius to the mean over the larger ones {da:.1f} (RAORL) vs "
                   f"{db:.1f} (ReBRAC) over {_count(len(drops), 'dataset')}")
        if da < 0 and db < 0:
            # the attack raised both scores: neither degraded, so "less" has no meaning here
            lines.append(f"- {what}: **not testable**: the attack raised both methods' scores ({numbers}).")
            continue
        verdict = "held" if da <= db else "did not hold"
        lines.append(f"- {what}: **{verdict}**: {numbers}.")
    return [*lines, ""]


# --------------------------------------------------------------------------- figures


def progress(results_dir: Path) -> list[str]:
    """How much of the sweep whose spec is ``results_dir/sweep.json`` has finished, and what is left,
    grouped by dataset and method (seeds not started are listed bare, the others with their state);
    no lines for a directory that is not a sweep's output.

    A trial counts as finished when its DONE marker holds every robustness sweep the spec asks of it
    (``raorl sweep --status``'s "done"), so tables built from partly evaluated trials say so.
    """
    spec_path = results_dir / SPEC_FILE
    if not spec_path.exists():
        return []
    spec = load_sweep_spec(spec_path)
    trials = expand_grid(spec)
    left: dict[tuple[str, str], list[str]] = {}
    for trial, status in zip(trials, sweep_status(trials, results_dir)):
        if status.state != "done":
            cfg = trial.train
            method = Method(cfg.algo, cfg.adversary, cfg.eps, cfg.alpha, tuple(cfg.set)).label(with_overrides=True)
            seeds = seed_range(cfg.seed, cfg.seeds)
            left.setdefault((cfg.dataset, method), []).append(seeds if status.state == "pending" else
                                                              f"{seeds} ({status.state})")
    n_left = sum(len(v) for v in left.values())
    lines = ["## Progress", "",
             f"{len(trials) - n_left} of the {_count(len(trials), 'trial')} of sweep `{spec.name}` have finished "
             f"(grid from `{spec_path}`; `raorl sweep {spec.name} --status` shows the same)."]
    if not left:
        return [*lines, ""]
    rows = [(dataset, method, ", ".join(seeds)) for (dataset, method), seeds in
            sorted(left.items(), key=lambda kv: (_dataset_order(kv[0][0]), kv[0][1]))]
    return [*lines, "", f"Not finished ({_count(n_left, 'trial')}; pending unless marked):", "",
            *_table(["dataset", "method", "seeds"], rows), ""]


def learning_curves(runs: Sequence[Run], out_dir: Path) -> list[Path]:
    """One PNG per dataset: normalised score against updates, mean over seeds ± std per method."""
    paths = []
    by_dataset: dict[str, dict[Method, list[Run]]] = {}
    for run in runs:
        by_dataset.setdefault(run.dataset, {}).setdefault(run.method, []).append(run)
    for dataset, methods in sorted(by_dataset.items()):
        fig = Figure(figsize=(6, 4), layout="constrained")
        ax = fig.subplots()
        for method in sorted(methods, key=_method_order):
            rows = [row for run in methods[method] for row in run.history]
            steps = sorted({int(r["step"]) for r in rows})
            vals = [[float(r["score_mean"]) for r in rows if int(r["step"]) == s] for s in steps]
            mean, std = np.array([np.mean(v) for v in vals]), np.array([np.std(v) for v in vals])
            (line,) = ax.plot(steps, mean, label=method.label())
            ax.fill_between(steps, mean - std, mean + std, color=line.get_color(), alpha=0.2)
        ax.set_xlabel("updates")
        ax.set_ylabel("normalised score")
        ax.set_title(dataset, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        path = out_dir / "curves" / f"{parse_spec(dataset).slug}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths


def robustness_figures(pairs: Sequence[tuple[Run, Any]], out_dir: Path) -> list[Path]:
    """raorl.robustness's Figure-2 plots (and mass x friction heatmaps), one per dataset, lines per method."""
    from raorl.robustness import plot_mass_friction_heatmap, plot_robustness

    paths = []
    by_dataset: dict[str, list[Any]] = {}
    for run, rec in pairs:
        # one line per method (pooling its runs' seeds), labelled as in the tables
        label = run.method.label()
        by_dataset.setdefault(run.dataset, []).append(dataclasses.replace(rec, run=label, run_dir=label))
    plots: list[tuple[str, Callable[[Any], bool], Callable[..., Any]]] = [
        ("", lambda r: r.condition.magnitude is not None, plot_robustness),
        ("_mass_friction", lambda r: r.condition.perturbation == "mass_friction", plot_mass_friction_heatmap)]
    for dataset, records in sorted(by_dataset.items()):
        for suffix, keep, plot in plots:
            chosen = [r for r in records if keep(r)]
            if chosen:
                path = out_dir / "robustness" / f"{parse_spec(dataset).slug}{suffix}.png"
                path.parent.mkdir(parents=True, exist_ok=True)
                plot(chosen, path)
                paths.append(path)
    return paths


# --------------------------------------------------------------------------- the report


README_START = "<!-- raorl report: start -->"
README_END = "<!-- raorl report: end -->"


def splice_block(path: Path, block: Sequence[str], start: str = README_START, end: str = README_END) -> None:
    """Replace the lines strictly between the lines ``start`` and ``end`` in ``path`` with ``block``."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    lines = path.read_text().splitlines()
    starts = [i for i, ln in enumerate(lines) if ln.strip() == start]
    ends = [i for i, ln in enumerate(lines) if ln.strip() == end]
    if len(starts) != 1 or len(ends) != 1 or ends[0] < starts[0]:
        raise ValueError(f"{path}: needs one line {start!r} followed by one line {end!r} "
                         f"(found {len(starts)} and {len(ends)})")
    new = [*lines[:starts[0] + 1], *block, *lines[ends[0]:]]
    atomic_write_bytes(path, ("\n".join(new) + "\n").encode())


def _demote(lines: Iterable[str]) -> list[str]:
    """Headings one level down, so the block sits under a section of the host file."""
    return [f"#{ln}" if ln.startswith("#") else ln for ln in lines]


def make_report(results_dir: str | Path, out_dir: str | Path | None = None, readme: str | Path | None = None) -> list[Path]:
    """Write report.md and the figures for every result under ``results_dir``; returns the files written.

    With ``readme``, the progress, claims, Table 1, ablations and attack tables also replace the block
    between README_START and README_END of that file, with figure links relative to it.
    """
    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise FileNotFoundError(f"{results_dir}: no such results directory")
    out = Path(out_dir) if out_dir is not None else results_dir / "report"
    runs = find_runs(results_dir)
    if not runs:
        raise ValueError(f"{results_dir}: no run directories (config.json + metrics.jsonl) found")
    pairs = find_robustness(results_dir, runs)
    scores = final_scores(runs)
    out.mkdir(parents=True, exist_ok=True)
    curve_pngs, robustness_pngs = learning_curves(runs, out), robustness_figures(pairs, out)
    figures = curve_pngs + robustness_pngs
    # the sections the README block shares with report.md, computed once
    summary = [*progress(results_dir), *claims(scores, pairs), *table1(scores), *ablation(scores)]
    lines = [f"# Results: {results_dir}", "", f"{len(runs)} runs, {len(scores)} (dataset, method) cells.", "",
             *summary, *robustness_tables(pairs, scores),
             "## Figures", "", *(f"- [{p.relative_to(out)}]({p.relative_to(out)})" for p in figures), ""]
    report = out / "report.md"
    report.write_text("\n".join(lines))
    if readme is None:
        return [report, *figures]
    readme = Path(readme)

    def link(png: Path, suffix: str = "") -> str:
        return f"[{png.stem}{suffix}]({Path(os.path.relpath(png, readme.resolve().parent)).as_posix()})"

    block = ["", f"Generated by `raorl report {results_dir} --readme {readme}` from {_count(len(runs), 'run')}.", "",
             *_demote([*summary, *robustness_tables(pairs, scores, attacks_only=True)]),
             "Figures (learning curves; robustness under attack and changed mass and friction): "
             + ", ".join([*map(link, curve_pngs), *(link(p, " (robustness)") for p in robustness_pngs)]) + ".", ""]
    splice_block(readme, block)
    return [report, *figures, readme]
