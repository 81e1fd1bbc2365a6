"""``raorl robustness``: evaluate run directories over one sweep, print the scores, write results and a plot."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from raorl.commands.robustness import OfflineRobustnessArgs, RobustnessArgs
from raorl.jsonl import write_rows
from raorl.robustness.agents import load_agent, load_agents
from raorl.robustness.evaluate import evaluate_robustness
from raorl.robustness.offline import OFFLINE_FILE, offline_scores, sample_states
from raorl.robustness.plots import plot_mass_friction_heatmap, plot_robustness
from raorl.robustness.records import RESULTS_CSV, RESULTS_JSON, group_by


def run_robustness_cli(args: RobustnessArgs) -> Iterator[str]:
    """``raorl robustness``: evaluate the runs, write results and a plot, yield the lines to print.

    The plot covers every point in the output directory, so sweeps of several invocations (e.g.
    a RAORL run and a ReBRAC run evaluated one after the other) end up in one figure.
    """
    agents = [agent for run_dir in args.runs for agent in load_agents(run_dir)]
    records = evaluate_robustness(agents, **args.evaluate_kwargs(), out_dir=args.out, workers=args.workers,
                                  loader=load_agent, redo=args.redo)
    out = Path(args.out)
    for run_records in group_by(records, lambda r: r.run_dir).values():
        n_seeds = len({r.seed for r in run_records})
        yield f"{run_records[0].run} ({run_records[0].condition.label}, {n_seeds} seed(s)):"
        for condition, cell in group_by(run_records, lambda r: r.condition).items():
            scores = np.array([r.score_mean for r in cell])
            where = (f"mass {condition.mass_ratio:g} friction {condition.friction_ratio:g}"
                     if condition.magnitude is None else f"{condition.magnitude:g}")
            spread = f" ± {scores.std():.1f} over {len(scores)} seeds" if len(scores) > 1 else " (one seed)"
            yield f"  {where}: normalised score {scores.mean():.1f}{spread}"
    if args.dynamics == "mass_friction":
        png = out / "mass_friction.png"
        plot_mass_friction_heatmap([out], png)
    else:
        png = out / "robustness.png"
        plot_robustness([out], png)
    yield f"results: {out / RESULTS_JSON}, {out / RESULTS_CSV}"
    yield f"plot: {png}"


def run_offline_cli(args: OfflineRobustnessArgs) -> Iterator[str]:
    """``raorl offline-robustness``: score every seed of every run on dataset states, write each run's
    :data:`OFFLINE_FILE`, yield the lines to print."""
    import dataclasses

    from raorl.data import load
    from raorl.runs.load import read_run_config

    sampled: dict[str, np.ndarray] = {}  # runs of one dataset (a sweep's seeds) share its load and its sample
    for run_dir in args.runs:
        config = read_run_config(run_dir)[0]
        dataset = args.dataset or config["dataset"]
        if dataset not in sampled:
            sampled[dataset] = sample_states(load(dataset).observations, args.states, args.seed)
        states = sampled[dataset]
        rows = []
        for agent in load_agents(run_dir):
            scores = offline_scores(agent, states, args.eps, args.attack_steps, args.seed)
            rows += [{**dataclasses.asdict(s), "dataset": dataset} for s in scores]
            mean = lambda field: np.mean([getattr(s, field) for s in scores])  # noqa: E731
            yield (f"{Path(run_dir).name} seed {agent.seed}: value drop {mean('value_drop'):.3f} "
                   f"({100 * mean('value_drop_rel'):.2f}% of |Q|), action change {mean('action_change'):.4f} "
                   f"(means over eps {', '.join(f'{e:g}' for e in args.eps)}; {len(states)} states of {dataset})")
        path = Path(run_dir) / OFFLINE_FILE
        write_rows(path, rows)
        yield f"  written: {path}"
