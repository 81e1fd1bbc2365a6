"""Per-method trial times of the CPU protocol, read from each finished trial's DONE marker.

    python results/cpu_protocol/diagnostics/trial_times.py > results/cpu_protocol/diagnostics/trial_times.txt

``duration_s`` is training + evaluation of one trial in one process (robustness evaluation excluded);
a trial resumed after a stop records only the part after the resume.
"""

import json
from collections import defaultdict
from pathlib import Path

trials = Path(__file__).resolve().parents[1] / "trials"
minutes: dict[str, list[float]] = defaultdict(list)
for done in sorted(trials.glob("*/DONE")):
    marker = json.loads(done.read_text())
    _, algo, variant, _ = marker["name"].split("__")
    minutes[f"{algo} {variant}"].append(marker["duration_s"] / 60)
print("| method | trials | min | max | mean (minutes) |\n|---|---:|---:|---:|---:|")
for method, values in sorted(minutes.items()):
    print(f"| {method} | {len(values)} | {min(values):.1f} | {max(values):.1f} | {sum(values) / len(values):.1f} |")
total = sum(sum(v) for v in minutes.values())
print(f"\n{sum(len(v) for v in minutes.values())} trials, {total / 60:.1f} core-hours of training + evaluation in all")
