#!/usr/bin/env bash
# The paper's full budget on one dataset: RAORL (ReBRAC + the relaxed state adversary, per-dataset
# eps/alpha from configs/) and the ReBRAC baseline, 1M updates at batch 1024, 4 seeds vmapped in one
# process each (paper Section 5: "averaged across four random seeds"; ReBRAC's defaults).
#
#   benchmarks/paper_budget.sh DATASET [OUT]     e.g. benchmarks/paper_budget.sh raorl/hopper/medium-expert-v0
#
# Meant for one GPU: installing a CUDA build of JAX (pip install -U "jax[cuda12]") is the user's
# job; the script checks jax.devices() first and stops if JAX sees no GPU (RAORL_ALLOW_CPU=1 runs
# it anyway: at the CPU speeds in cpu_protocol.yaml, about 4 days on 2 cores). Expected time on one
# modern GPU: about 10 minutes for both trials, from the fused lax.scan + vmap update (a few
# thousand 4-seed updates per second) plus 20 evaluations per trial. This was NOT measured (it has not
# been run on a GPU yet); each trial's DONE file records its duration_s.
# STEPS and EVAL_EVERY in the environment shrink the budget for a smoke test.
# RORL=1 adds the robust baseline at its own budget: RORL-2 and RORL-10 (its published benchmark settings,
# configs/rorl/), RORL_STEPS updates (default 3 x STEPS: RORL's 3000 epochs x 1000 updates) of batch 256, 4 seeds.
#
# Results use the sweep layout (OUT/trials/<name>/, as `raorl sweep`), so `raorl report OUT`
# reads them; the script writes OUT/report/ itself at the end. Rerunning the same command resumes
# an interrupted run from its last checkpoint (every 50k updates) and skips finished trials.
set -euo pipefail

if [ $# -lt 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
DATASET="$1"
SLUG="$(echo "${DATASET#raorl/}" | tr '/' '-' | sed 's/\.hdf5$//; s/[^A-Za-z0-9._-]/_/g')"
OUT="${2:-results/paper_budget/$SLUG}"
PY="${PYTHON:-python}"
STEPS="${STEPS:-1000000}"
EVAL_EVERY="${EVAL_EVERY:-50000}"
RORL_STEPS="${RORL_STEPS:-$((STEPS * 3))}"

set +e
"$PY" - <<'PYEOF'
import sys
import jax
devices = jax.devices()
print(f"jax {jax.__version__} devices: {devices}")
sys.exit(0 if any(d.platform != "cpu" for d in devices) else 3)
PYEOF
rc=$?
set -e
if [ "$rc" -eq 3 ] && [ "${RAORL_ALLOW_CPU:-0}" != "1" ]; then
  echo "paper_budget: JAX sees no GPU. Install a CUDA build (pip install -U \"jax[cuda12]\") or set RAORL_ALLOW_CPU=1 to run on CPU anyway." >&2
  exit 1
elif [ "$rc" -ne 0 ] && [ "$rc" -ne 3 ]; then
  echo "paper_budget: could not import jax (exit $rc)" >&2
  exit 1
fi

mkdir -p "$OUT"
cat > "$OUT/spec.yaml" <<YAML
# written by benchmarks/paper_budget.sh: the paper's budget on $DATASET
name: paper_budget-$SLUG
steps: $STEPS
batch_size: 1024
profile: d4rl-1m   # CORL's D4RL weights, whatever STEPS is
seeds: 4
seeds_per_trial: null   # the 4 seeds vmapped in one process per method
eval_every: $EVAL_EVERY
eval_episodes: 10
grids:
  - datasets: ["$DATASET"]
    algorithms: [rebrac]
    adversary: [true, false]
YAML
if [ "${RORL:-0}" = "1" ]; then
  for n in 2 10; do
    cat >> "$OUT/spec.yaml" <<YAML
  - datasets: ["$DATASET"]   # RORL-$n at RORL's budget
    algorithms: [rorl]
    adversary: [false]
    set: [num_critics=$n]
    steps: $RORL_STEPS
    batch_size: 256
    tag: n$n
YAML
  done
fi

# local backend: the trials run one after another in this process, each with the whole GPU
# (Ray's one-CPU-per-trial scheduling and single-threaded XLA are for CPU machines)
"$PY" - "$OUT" <<'PYEOF'
import sys
import time
from pathlib import Path

from raorl.report import make_report
from raorl.sweep import SweepArgs, run_sweep_cli

out = Path(sys.argv[1])
t0 = time.time()
for line in run_sweep_cli(SweepArgs(config=str(out / "spec.yaml"), out=out, backend="local")):
    print(line)
print(f"training and evaluation took {(time.time() - t0) / 60:.1f} min")
for path in make_report(out):
    print(path)
PYEOF
