#!/usr/bin/env bash
# README command 1's job, timed from a fresh clone with a fresh Minari root, on 2 idle cores
# usage (raorl installed in the active environment, nothing else running): scripts/quickstart_timing.sh
# writes runs/ under the checkout; results/quickstart/ holds the 2026-12-16 output (time.txt, each seed's metrics)
cd "$(dirname "$0")/.."

export MPLBACKEND=Agg
unset XLA_FLAGS
for seed in 0 1 2; do
  export MINARI_DATASETS_PATH=/tmp/qs_minari_$seed RAORL_CACHE_DIR=/tmp/qs_cache_$seed
  rm -rf $MINARI_DATASETS_PATH $RAORL_CACHE_DIR
  echo "=== seed $seed $(date +%T)"
  if [ $seed = 0 ]; then args=""; else args="--seed $seed"; fi
  /usr/bin/time -f "wall %e s, user %U s, sys %S s, max RSS %M KB" raorl train $args 2>&1 | tr '\r' '\n' | grep -v "upd/s\|it/s\|%|" | tail -12
done
echo "=== end $(date +%T)"
