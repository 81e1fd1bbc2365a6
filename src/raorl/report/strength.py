"""How far the relaxed state adversary moves the Bellman target: the report's Adversary strength section.

Every update logs ``adv_value_drop``, the mean over the batch of V'(s') - V'(adv(s')) (the target
critics' value at the clean next state minus at the perturbed one, paper Eq. 5-6), beside
``q_mean``. Each backup's target (paper Eq. 7) moves down by gamma (1 - alpha) times that drop; a
drop d the same in every state lowers the critic's fixed point by gamma (1 - alpha) d / (1 - gamma)
(9.9 d at gamma 0.99, alpha 0.9; 99.9 d at AntMaze's gamma 0.999). The ratio of that shift to Q thus
says how much the adversary can change what the critic learns.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np

from raorl.markdown import table
from raorl.report.runs import Method, Run
from raorl.report.scores import dataset_order, method_order


def fixed_point_gain(gamma: float | None, alpha: float | None) -> float:
    """gamma (1 - alpha) / (1 - gamma): how much a uniform value drop moves the critic's fixed point (paper Eq. 7);
    NaN where the run's config does not record gamma or alpha."""
    if gamma is None or alpha is None or gamma >= 1.0:
        return float("nan")
    return gamma * (1.0 - alpha) / (1.0 - gamma)


def adversary_strength(runs: Sequence[Run]) -> list[str]:
    """Per (dataset, adversarial method): the drop and Q logged at each seed's last evaluation (means over that
    interval's updates), mean over seeds; no lines without adversarial runs."""
    cells: dict[tuple[str, Method], list[tuple[float, float, float]]] = defaultdict(list)
    for run in runs:
        if not run.method.adversary:
            continue
        gain = fixed_point_gain(run.gamma, run.alpha)
        cells[(run.dataset, run.method)] += [(float(r["adv_value_drop"]), float(r["q_mean"]), gain)
                                             for r in run.last_rows.values() if "adv_value_drop" in r and "q_mean" in r]
    cells = {key: values for key, values in cells.items() if values}
    if not cells:
        return []
    rows = []
    for (dataset, method), values in sorted(cells.items(), key=lambda kv: (dataset_order(kv[0][0]),
                                                                           method_order(kv[0][1]))):
        drop, q, gain = np.mean(values, axis=0)
        rows.append((dataset, method.label(), str(len(values)), f"{drop:.3g}", f"{q:.1f}",
                     f"{100 * drop / q:.3f}%" if q else "–",
                     f"{100 * gain * drop / q:.2f}%" if q and np.isfinite(gain) else "–"))
    return ["## Adversary strength", "",
            "How far the adversary lowers the target critics' value at the next state: V'(s') - V'(adv(s')) over the "
            "updates of each seed's last evaluation interval (metrics.jsonl `adv_value_drop`), beside the critic's "
            "mean Q, means over seeds. Each backup's target moves down by gamma (1 - alpha) times the drop (paper "
            "Eq. 7); a drop the same in every state lowers the critic's fixed point by gamma (1 - alpha) / (1 - gamma) "
            "times it (9.9 times at gamma 0.99, alpha 0.9; 99.9 at gamma 0.999): the last column, from each run's "
            "gamma and alpha.", "",
            *table(["dataset", "method", "seeds", "value drop", "mean Q", "drop / Q", "fixed-point shift / Q"], rows),
            ""]
