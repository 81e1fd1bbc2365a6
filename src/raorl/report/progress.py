"""How much of a sweep has finished, for a sweep's output directory."""

from __future__ import annotations

from pathlib import Path

from raorl.markdown import count, table
from raorl.report.compute import Timed, mean_train_s
from raorl.report.runs import Method
from raorl.report.scores import dataset_order
from raorl.sweep import SPEC_FILE, expand_grid, load_sweep_spec, seed_range, sweep_status


def progress(results_dir: Path, timed: Timed = ()) -> list[str]:
    """How much of the sweep whose spec is ``results_dir/sweep.json`` has finished, and what is left,
    grouped by dataset and method (seeds not started are listed bare, the others with their state),
    with the training time the rest needs at the mean time of the method's finished runs (``timed``);
    no lines for a directory that is not a sweep's output.

    A trial counts as finished when its DONE marker holds every robustness sweep the spec asks of it
    (``raorl sweep --status``'s "done"), so tables built from partly evaluated trials say so.
    """
    spec_path = results_dir / SPEC_FILE
    if not spec_path.exists():
        return []
    spec = load_sweep_spec(spec_path)
    trials = expand_grid(spec)
    per_method = mean_train_s(timed)
    left: dict[tuple[str, str], list[str]] = {}
    need_s, timed, unknown = 0.0, False, set()
    for trial, status in zip(trials, sweep_status(trials, results_dir)):
        if status.state != "done":
            cfg = trial.train
            method = Method(cfg.algo, cfg.adversary, cfg.eps, cfg.alpha, tuple(cfg.set),
                            None if cfg.eps_unit == "state_change" else cfg.eps_unit)
            seeds = seed_range(cfg.seed, cfg.seeds)
            left.setdefault((cfg.dataset, method.label(with_overrides=True)), []).append(
                seeds if status.state == "pending" else f"{seeds} ({status.state})")
            if status.step >= status.steps:
                continue  # trained; only its robustness sweeps are left
            if method in per_method:
                need_s += per_method[method] * (1 - status.step / status.steps)
                timed = True
            else:
                unknown.add(method.label(with_overrides=True))
    n_left = sum(len(v) for v in left.values())
    lines = ["## Progress", "",
             f"{len(trials) - n_left} of the {count(len(trials), 'trial')} of sweep `{spec.name}` have finished "
             f"(grid from `{spec_path}`; `raorl sweep {spec.name} --status` shows the same)."]
    if not left:
        return [*lines, ""]
    rows = [(dataset, method, ", ".join(seeds)) for (dataset, method), seeds in
            sorted(left.items(), key=lambda kv: (dataset_order(kv[0][0]), kv[0][1]))]
    estimate = ([_estimate(need_s, timed, sorted(unknown)), ""] if per_method else [])
    return [*lines, "", f"Not finished ({count(n_left, 'trial')}; pending unless marked):", "",
            *table(["dataset", "method", "seeds"], rows), "", *estimate]


def _estimate(need_s: float, timed: bool, unknown: list[str]) -> str:
    """The sentence on the training time left: ``need_s`` seconds for the trials of methods with a finished trial
    (``timed``: there are such trials), and the methods (``unknown``) whose trials cannot be timed yet; a sweep
    whose trials are all trained has only robustness sweeps left, and says that rather than "0.0 more hours"."""
    untimed = f"{', '.join(unknown)} (no finished trial yet)"
    if timed:
        return ("At the mean training time of each method's finished trials (Compute), the rest needs about "
                f"{need_s / 3600:.1f} more hours of one process, robustness sweeps not included"
                + (f"; not counted: {untimed}" if unknown else "") + ".")
    if unknown:
        return f"The training left cannot be timed yet: it is all of {untimed}."
    return "Every trial is trained; what is left is robustness sweeps."
