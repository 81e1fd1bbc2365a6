"""Two methods' robustness curves compared over chosen magnitudes, as the report judges its claims.

For every dataset and sweep (attack or changed dynamics) that both methods have, prints the mean ± std
over agents at each magnitude in [LOW, HIGH], each agent's mean score over those magnitudes, and
P(A > B) over the agents with its 95% stratified bootstrap interval and verdict (raorl.stats: held above
0.5, did not hold below, inconclusive when the interval contains 0.5). Usage, from the repository root:

    python scripts/robustness_compare.py RUNS_DIR ROBUSTNESS_DIR [--levels LOW HIGH] [--a RAORL] [--b ReBRAC]

RUNS_DIR holds the trained run directories (their config.json says each run's method), ROBUSTNESS_DIR the
folders `raorl robustness` wrote (searched recursively; a record is matched to its run by the run
directory's name). docs/antmaze_cpu.md's friction test is its output for results/antmaze_stress/friction_test.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from raorl import stats
from raorl.markdown import fmt, table
from raorl.report.runs import Method, Run, find_robustness, find_runs
from raorl.report.tables import Curve, robustness_curves


def _pick(curves: dict[Method, Any], name: str) -> Any | None:
    """The curve of the method labelled ``name`` (its full label, or its base label when that is unique)."""
    exact = [c for m, c in curves.items() if m.label() == name]
    loose = [c for m, c in curves.items() if m.base_label == name]
    found = exact or loose
    if len(found) > 1:
        raise SystemExit(f"{name!r} names {len(found)} methods here; give a full label ({sorted(m.label() for m in curves)})")
    return found[0] if found else None


def compare(pairs: Sequence[tuple[Run, Any]], a: str, b: str, low: float, high: float) -> list[str]:
    """Markdown lines: per dataset and sweep with both methods, the table, the agents' means and the verdict."""
    out: list[str] = []
    for (dataset, label), curves in sorted(robustness_curves(pairs).items()):
        ca, cb = _pick(curves, a), _pick(curves, b)
        if ca is None or cb is None:
            continue
        xs = sorted(set(ca.within(low, high).points) & set(cb.within(low, high).points))
        if not xs:
            continue
        # both methods over the same magnitudes: a level only one of them has would bias its mean
        ca, cb = (Curve({x: c.points[x] for x in xs}) for c in (ca, cb))
        rows = [[f"{x:g}", fmt(ca.mean(x), ca.std(x)), fmt(cb.mean(x), cb.std(x))] for x in xs]
        ma, mb = ca.means(), cb.means()
        out += [f"## {dataset}, {label}: magnitudes {', '.join(f'{x:g}' for x in xs)}", "",
                *table(["magnitude", a, b], rows), ""]
        for name, means in ((a, ma), (b, mb)):
            per_agent = ", ".join(f"{v:.1f}" for _, v in sorted(means.items()))
            out.append(f"- {name}: mean over these magnitudes per agent {per_agent} (mean {np.mean(list(means.values())):.1f})")
        p = stats.probability_of_improvement(np.array(list(ma.values()))[:, None], np.array(list(mb.values()))[:, None])
        out += [f"- P({a} > {b}) = {p.text(2)}: **{stats.verdict(p)}** ({len(ma)} vs {len(mb)} agents)", ""]
    return out


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs_dir", type=Path, help="directory holding the trained run directories")
    parser.add_argument("robustness_dir", type=Path, help="directory holding `raorl robustness` output folders")
    parser.add_argument("--levels", type=float, nargs=2, default=(-math.inf, math.inf), metavar=("LOW", "HIGH"),
                        help="compare over the magnitudes in [LOW, HIGH] (default: all)")
    parser.add_argument("--a", default="RAORL", help="method A's label (default RAORL)")
    parser.add_argument("--b", default="ReBRAC", help="method B's label (default ReBRAC)")
    args = parser.parse_args(argv)
    pairs = find_robustness(args.robustness_dir, find_runs(args.runs_dir))
    lines = compare(pairs, args.a, args.b, *args.levels)
    if not lines:
        raise SystemExit(f"no sweep under {args.robustness_dir} has both {args.a} and {args.b} at magnitudes in "
                         f"[{args.levels[0]:g}, {args.levels[1]:g}]")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
