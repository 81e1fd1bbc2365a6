#!/usr/bin/env bash
# README command 1's job, timed from a fresh clone with a fresh Minari root, on idle cores
# usage (raorl installed in the active environment, nothing else running):
#   scripts/quickstart_timing.sh [OUT_DIR [SEED ...]]     (defaults: results/quickstart, seeds 0 1 2)
# each seed's run goes to OUT_DIR/seedK (its metrics, config.json, agent files) and the printed lines to
# OUT_DIR/time.txt; XLA_FLAGS is left as the caller set it (unset: raorl's own one-thread default)
cd "$(dirname "$0")/.."
out=${1:-results/quickstart}; shift || true
seeds=${*:-0 1 2}
mkdir -p "$out"
export MPLBACKEND=Agg
{
  echo "=== $(date -u +%F) cpu: $(python -c 'from raorl.machine import cpu_identity; print(cpu_identity())')"
  echo "=== XLA_FLAGS=${XLA_FLAGS:-(unset)} load average: $(cut -d' ' -f1-3 /proc/loadavg)"
  for seed in $seeds; do
    export MINARI_DATASETS_PATH=/tmp/qs_minari_$seed RAORL_CACHE_DIR=/tmp/qs_cache_$seed
    rm -rf "$MINARI_DATASETS_PATH" "$RAORL_CACHE_DIR" "$out/seed$seed"
    echo "=== seed $seed $(date -u +%T)"
    /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M KB" raorl train --seed "$seed" --out "$out/seed$seed" 2>&1 \
      | tr '\r' '\n' | grep -v "upd/s\|it/s\|%|" | tail -12
    # timing and scores are what it records: the run's checkpoint, TensorBoard files and agents are dropped
    rm -rf "$out/seed$seed/checkpoint" "$out/seed$seed/tb" "$out/seed$seed"/agent_seed*.safetensors
  done
  echo "=== end $(date -u +%T)"
} | tee -a "$out/time.txt"
