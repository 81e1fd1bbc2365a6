"""Per-method trial times of a sweep, read from each finished trial's DONE marker.

    python scripts/trial_times.py results/cpu_protocol > results/cpu_protocol/diagnostics/trial_times.txt

``duration_s`` is training + evaluation of one trial in one process (robustness evaluation excluded);
a trial resumed after a stop records only the part after the resume. The figures of docs/cpu_protocol.md
and docs/tuning.md come from this script; the Compute section of ``raorl report`` counts resumed
trials whole (raorl.report.compute).
"""

import argparse
import json
from collections import defaultdict
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results_dir", type=Path, help="a sweep's output directory (its trials/*/DONE are read)")
    args = parser.parse_args()
    minutes: dict[str, list[float]] = defaultdict(list)
    for done in sorted((args.results_dir / "trials").glob("*/DONE")):
        marker = json.loads(done.read_text())
        # <dataset>__<algo>__<variant>[__<tag>]__s<seeds>: the method is everything between dataset and seeds
        method = " ".join(marker["name"].split("__")[1:-1])
        minutes[method].append(marker["duration_s"] / 60)
    print("| method | trials | min | max | mean (minutes) |\n|---|---:|---:|---:|---:|")
    for method, values in sorted(minutes.items()):
        print(f"| {method} | {len(values)} | {min(values):.1f} | {max(values):.1f} | {sum(values) / len(values):.1f} |")
    total = sum(sum(v) for v in minutes.values())
    print(f"\n{sum(len(v) for v in minutes.values())} trials, {total / 60:.1f} core-hours of training + evaluation in all")


if __name__ == "__main__":
    main()
