"""A spec's trials: the cross products of its grids, named, one TrainConfig each, and the ``--only`` selection."""

from __future__ import annotations

import dataclasses
import fnmatch
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from raorl.data.spec import parse as parse_spec
from raorl.sweep.spec import GridSpec, RobustnessSpec, SweepSpec
from raorl.commands.train import TrainConfig


@dataclass(frozen=True)
class Trial:
    """One training run of the sweep (one run directory), with the robustness sweeps it gets."""

    name: str
    """Directory name under OUT/trials/, readable and deterministic."""
    train: TrainConfig
    """What raorl.train.train runs (out and resume are filled in when it runs)."""
    robustness: tuple[RobustnessSpec, ...] = ()
    """Robustness sweeps evaluated on this trial after training."""
    final_episodes: int | None = None
    """Episodes of the final evaluation of the trained agent files (SweepSpec.final_episodes); None: none."""


def variant_tag(adversary: bool, eps: float | None, alpha: float | None, eps_unit: str | None = None) -> str:
    """``base``, ``raorl`` (per-dataset defaults) or e.g. ``raorl_eps0.05_alpha0.9``; a radius in state std units
    reads ``eps0.03std``."""
    if not adversary:
        return "base"
    parts = ["raorl"]
    if eps is not None:
        parts.append(f"eps{eps:g}{'std' if eps_unit == 'state_std' else ''}")
    if alpha is not None:
        parts.append(f"alpha{alpha:g}")
    return "_".join(parts)


def seed_range(first: int, n: int) -> str:
    """The seeds first..first+n-1 as trial names and reports write them: ``3`` or ``0-2``."""
    return f"{first}" if n == 1 else f"{first}-{first + n - 1}"


def seed_groups(spec: SweepSpec, grid: GridSpec | None = None) -> list[tuple[int, int]]:
    """(first seed, number of seeds) of each trial of one configuration of ``grid`` (default: the spec's seeds)."""
    first, seeds = spec.train.seed, (grid.seeds if grid is not None and grid.seeds else spec.train.seeds)
    per = spec.seeds_per_trial or seeds
    return [(s, min(per, first + seeds - s)) for s in range(first, first + seeds, per)]


def expand_grid(spec: SweepSpec) -> list[Trial]:
    """Every trial of the spec, in spec order; adversary-off trials are not crossed with eps/alpha.

    Names are ``<dataset>__<algo>__<base|raorl[_eps.._alpha..]>[__<tag>]__s<first>[-<last>]``.
    """
    trials: dict[str, Trial] = {}
    for g, grid in enumerate(spec.grids):
        for dataset in grid.datasets:
            for algo in grid.algorithms:
                for adversary in grid.adversary:
                    # the base algorithm has no eps or alpha: one trial, not one per (eps, alpha)
                    pairs = [(e, a) for e in grid.eps for a in grid.alpha] if adversary else [(None, None)]
                    for eps, alpha in pairs:
                        for first, n in seed_groups(spec, grid):
                            seeds = f"s{seed_range(first, n)}"
                            unit = grid.eps_unit if adversary else None
                            parts = [parse_spec(dataset).slug, algo, variant_tag(adversary, eps, alpha, unit)]
                            name = "__".join([*parts, *([grid.tag] if grid.tag else []), seeds])
                            if name in trials:
                                raise ValueError(f"grids[{g}] repeats trial {name}; give the grids distinct `tag`s")
                            robust = tuple(r for r in spec.robustness if dataset in r.datasets
                                           and algo in r.algorithms and adversary in r.adversary)
                            attacked = any(r.attack == "min_q" for r in robust)
                            cfg = dataclasses.replace(
                                spec.train, dataset=_dataset_ref(dataset), algo=algo, adversary=adversary,
                                alpha=alpha, eps=eps, eps_unit=unit, seeds=n, seed=first, set=spec.train.set + grid.set,
                                steps=grid.steps or spec.train.steps,
                                batch_size=grid.batch_size or spec.train.batch_size,
                                save_critic=spec.save_critics == "all" or attacked)
                            trials[name] = Trial(name, cfg, robust, spec.final_episodes)
    return list(trials.values())


def _dataset_ref(dataset: str) -> str:
    # Ray runs trials in their own working directories: a relative file path must become absolute
    return str(Path(dataset).resolve()) if Path(dataset).exists() else dataset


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
