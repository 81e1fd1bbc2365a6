"""How far the locally built datasets on this machine are from those a sweep's trials were trained on.

    python scripts/dataset_drift.py results/cpu_protocol > results/cpu_protocol/diagnostics/dataset_drift.txt

For each dataset the trials name: the largest relative difference, over state dimensions, between the
state std (and the mean |s'-s|) each trial's config.json recorded and those of the dataset as built here.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from raorl.data import load


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results_dir", type=Path, help="a sweep's output directory (its trials/*/config.json are read)")
    args = parser.parse_args()
    recorded = {}
    for cfg_path in sorted((args.results_dir / "trials").glob("*/config.json")):
        cfg = json.loads(cfg_path.read_text())
        recorded.setdefault(cfg["dataset"], cfg)
    print("| dataset | max rel. diff of state std | max rel. diff of mean abs(s'-s) | return mean here |\n"
          "|---|---:|---:|---:|")
    for name, cfg in sorted(recorded.items()):
        stats = load(name).stats
        std = np.max(np.abs(stats.obs_std - np.asarray(cfg["obs_std"])) / np.asarray(cfg["obs_std"]))
        diff = np.max(np.abs(stats.state_diff - np.asarray(cfg["state_diff"])) / np.asarray(cfg["state_diff"]))
        print(f"| `{name}` | {std:.2%} | {diff:.2%} | {stats.return_mean:.1f} |")


if __name__ == "__main__":
    main()
