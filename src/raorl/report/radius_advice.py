"""The radius study read as advice, in a few lines a README can hold: on each dataset, which training radius made
ReBRAC degrade less under the min-Q attack without leaving the data's level, or that none did, and whether eps
can be chosen from data alone. Every statement is one of the spec's verdicts (configs/sweeps/radius_study.yaml),
as :mod:`raorl.report.radius` computes them; nothing here judges anew."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from raorl import stats
from raorl.markdown import count
from raorl.report.radius import DatasetReading, Reading, dataset_taus, recommended

LEARNED = ("above the data", "at the data's level")
"""Clean-score standings that count as having learned (the report's rule for the base algorithms)."""


def _seeds(reading: DatasetReading) -> str:
    counts = {r.method.label(): r.seeds for r in (reading.base, *reading.variants)}
    if len(set(counts.values())) == 1:
        return f"{count(next(iter(counts.values())), 'seed')} each"
    return "seeds: " + ", ".join(f"{label} {n}" for label, n in counts.items())


def _text(estimate: stats.Estimate | None, digits: int = 1) -> str:
    return "–" if estimate is None else estimate.text(digits)


def _area(r: Reading) -> str:
    return _text(r.areas.get("min_q"))


def _labels(readings: Sequence[Reading]) -> str:
    return ", ".join(r.method.label() for r in readings)


def _cost(v: Reading) -> str:
    """The clean-score cost against ReBRAC, read the right way round: a negative cost is a clean score above ReBRAC's."""
    if v.cost is not None and v.cost.value < 0:
        gain = stats.Estimate(-v.cost.value, -v.cost.high, -v.cost.low)
        return f"with a clean score {_text(gain)} above ReBRAC's"
    return f"at a clean cost of {_text(v.cost)}"


def _verdict(p: stats.Estimate | None) -> str | None:
    return None if p is None else stats.verdict(p)


@dataclass(frozen=True)
class Sorted:
    """A judged dataset's RAORL variants by what their verdicts say (each list in the table's order)."""

    helped: tuple[Reading, ...]
    """Degrades less (P(drop < ReBRAC's) held), scores more under the attack (P(min-Q area > ReBRAC's) held),
    clean score at the data's level or above."""
    lower: tuple[Reading, ...]
    """Degrades less and learned, but not shown to score more under the attack: a smaller drop from a lower start."""
    cautious: tuple[Reading, ...]
    """Degrades less with its clean score below the data's: not learned (the paper's over-caution, Sec. 4.3)."""
    worse: tuple[Reading, ...]
    """Degrades more than ReBRAC (P(drop < ReBRAC's) did not hold), and not in ``stronger``."""
    stronger: tuple[Reading, ...]
    """Learned and scores more under the attack (P(min-Q area > ReBRAC's) held) without degrading less: a better
    policy under the attack, not a more robust one (its drop from eps 0 is as large as ReBRAC's or larger)."""

    @property
    def pick(self) -> Reading | None:
        """The radius to train with: the helped variant with the highest mean min-Q area."""
        return max(self.helped, key=lambda v: v.areas["min_q"].value) if self.helped else None


def sort_variants(reading: DatasetReading) -> Sorted | None:
    """The variants with a verdict, sorted by it; None where ReBRAC is not judged to have learned (the spec's rule:
    its mean final score at least the data's level, over at least 3 finished seeds)."""
    if not reading.base_learned:
        return None
    held = [v for v in reading.variants if v.drop_verdict == "held"]
    learned = [v for v in held if v.standing in LEARNED]
    helped = [v for v in learned if _verdict(v.p_area) == "held" and v.areas.get("min_q") is not None]
    stronger = [v for v in reading.variants if v.drop_verdict not in (None, "held") and v.standing in LEARNED
                and _verdict(v.p_area) == "held"]
    return Sorted(tuple(helped), tuple(v for v in learned if v not in helped),
                  tuple(v for v in held if v.standing not in LEARNED),
                  tuple(v for v in reading.variants if v.drop_verdict == "did not hold" and v not in stronger),
                  tuple(stronger))


def _higher_start(v: Reading, base: Reading) -> str:
    """Where the variant's clean score beats ReBRAC's (P(clean > ReBRAC) held): its larger drop starts higher."""
    if _verdict(v.p_clean) != "held":
        return ""
    return f" from a higher clean score ({_text(v.clean)} against ReBRAC's {_text(base.clean)})"


def _stronger(v: Reading, base: Reading) -> str:
    drop = "degrading more" if v.drop_verdict == "did not hold" else "without degrading less"
    return (f"{v.method.label()} scored more than ReBRAC under the min-Q attack (min-Q area {_area(v)} against "
            f"{_area(base)}; P(area > ReBRAC's) {_text(v.p_area, 2)}){_higher_start(v, base)}, {drop}: a stronger "
            f"policy, not a more robust one.")


def dataset_advice(reading: DatasetReading) -> str:
    """One line: the dataset, its budget and seeds, and what the verdicts say a user should train with there
    (:class:`Sorted`); variants without a verdict yet (fewer than 3 seeds) are named as such."""
    base = reading.base
    head = f"- **{reading.dataset}** ({', '.join(f'{s:,}' for s in reading.steps)} updates, {_seeds(reading)}): "
    verdicts = sort_variants(reading)
    if verdicts is None:
        if reading.base_learned is None:
            return head + "not judged yet (fewer than 3 finished ReBRAC seeds, or no data level recorded)."
        return head + (f"ReBRAC did not learn here (mean final score {reading.base_final[0]:.1f} against the "
                       f"data's {reading.level.level:.1f}), so nothing is judged.")
    pending = [v for v in reading.variants if v.drop_verdict is None]
    if len(pending) == len(reading.variants):
        return head + "not judged yet (fewer than 3 seeds of every RAORL radius)."
    pick = verdicts.pick
    if pick is not None:
        text = (f"train with {pick.method.label()}: it degrades less than ReBRAC under the min-Q attack and scores "
                f"more under it (min-Q area {_area(pick)} against ReBRAC's {_area(base)}; P(area > ReBRAC's) "
                f"{_text(pick.p_area, 2)}), {_cost(pick)}.")
    else:
        best = next((v for v in reading.variants if v.method == reading.best), None)
        text = ("none helped: no radius made ReBRAC degrade less and score more under the min-Q attack with its "
                "clean score at the data's level or above")
        text += (f"; the best min-Q area, {best.method.label()}'s {_area(best)}, against ReBRAC's {_area(base)}, "
                 f"{_cost(best)}." if best is not None else ".")
    if verdicts.lower:
        text += (f" {_labels(verdicts.lower)} dropped less from a lower clean score without scoring more under the "
                 f"attack (min-Q area {', '.join(_area(v) for v in verdicts.lower)}).")
    if verdicts.cautious:
        text += f" {_labels(verdicts.cautious)} dropped less only with its clean score below the data's (over-caution)."
    if verdicts.stronger:
        text += "".join(f" {_stronger(v, base)}" for v in verdicts.stronger)
    for v in verdicts.worse:
        text += f" {v.method.label()} degraded more than ReBRAC{_higher_start(v, base)}."
    if pending:
        text += f" Not judged yet (fewer than 3 seeds): {_labels(pending)}."
    return head + text


def advice(readings: Sequence[DatasetReading], report_link: str) -> list[str]:
    """The few lines: a lead naming the rule and where the tables are, one line per dataset, the offline verdict and
    a last line in short."""
    taus = dataset_taus(readings)
    has_scores = any(taus.values())
    chosen = recommended(taus)
    judged = [(r.dataset, v) for r in readings if (v := sort_variants(r)) is not None]
    picks = [(d, v.pick) for d, v in judged if v.pick is not None]
    short = ("; ".join(f"{pick.method.label()} helped on {d}" for d, pick in picks) if picks else
             "no radius helped on any dataset judged: at this budget the relaxed adversary buys no measurable "
             "robustness over ReBRAC under the min-Q attack")
    stronger = [(d, s) for d, v in judged for s in v.stronger]
    if stronger:
        short += "; " + "; ".join(f"{s.method.label()} scored more than ReBRAC under the attack on {d}, without "
                                  f"degrading less (a stronger policy, not a more robust one)" for d, s in stronger)
    lines = ["", "**Which radius to train RAORL with** (ReBRAC base at batch 256; 95% bootstrap intervals over seeds; "
             "a radius helped where it degrades less and scores more than ReBRAC under the min-Q attack, each judged "
             f"on P(X > ReBRAC) with its interval above 0.5, its clean score at the data's level or above; full "
             f"tables: {report_link}):", "", *map(dataset_advice, readings)]
    if has_scores:
        lines.append(f"- **Choosing eps without a simulator** (`raorl offline-robustness`): "
                     + (f"{', '.join(chosen)} ranks the agents' min-Q robustness on every dataset." if chosen else
                        "no offline score ranks the agents on every dataset, so none is recommended."))
    return [*lines, f"- **In short**: {short}.", ""]
