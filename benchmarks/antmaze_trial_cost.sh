#!/usr/bin/env bash
# What one antmaze_cpu trial costs on this machine: updates/s of ReBRAC, RAORL and IQL on AntMaze-shaped data
# and the time of one 20-episode evaluation, from 4,000 updates each (the second 2,000, after compilation).
# Builds a 100k-step raorl/antmaze/umaze-small-v0 from the shipped goal-reaching ant into a scratch Minari root.
#   benchmarks/antmaze_trial_cost.sh [SCRATCH_DIR] [CORE]      (default /tmp/antmaze_trial_cost, core 0)
set -euo pipefail
scratch=${1:-/tmp/antmaze_trial_cost}
core=${2:-0}
export MINARI_DATASETS_PATH=$scratch/minari RAORL_CACHE_DIR=$scratch/cache MPLBACKEND=Agg
export XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
mkdir -p "$scratch"
run() { taskset -c "$core" raorl "$@"; }
run data build raorl/antmaze/umaze-small-v0
run data info raorl/antmaze/umaze-small-v0
common=(--dataset raorl/antmaze/umaze-small-v0 --steps 4000 --eval-every 2000 --eval-episodes 20 --profile d4rl-1m)
rm -rf "$scratch"/rebrac "$scratch"/raorl "$scratch"/iql
run train "${common[@]}" --algo rebrac --no-adversary --out "$scratch/rebrac"
run train "${common[@]}" --algo rebrac --out "$scratch/raorl"
run train "${common[@]}" --algo iql --out "$scratch/iql"
python3 - "$scratch" <<'PY'
import json, sys
from pathlib import Path
for name in ("rebrac", "raorl", "iql"):
    last = json.loads((Path(sys.argv[1]) / name / "metrics.jsonl").read_text().splitlines()[-1])
    upd = last["updates_per_s"]
    eval_s = last["wall_s"] - 2000 / upd
    print(f"{name:7s} {upd:6.1f} updates/s, 20-episode evaluation {eval_s:4.1f} s, "
          f"a 200k-update trial with 10 evaluations {(200_000 / upd + 10 * eval_s) / 60:5.1f} min")
PY
