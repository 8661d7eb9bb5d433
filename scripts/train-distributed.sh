#!/usr/bin/env bash
# Runs one vte-trainer stage data-parallel on this machine: N ranks, one
# process each with one torch and one OpenBLAS thread, joined the way
# torchrun joins them (RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT,
# LOCAL_RANK). Rank 0 prints and writes the run folder; rank r > 0 logs to
# <log_dir>/rank<r>.log. When a rank fails the others are stopped, and the
# exit code is the first failure's. Resume a stopped run with --resume, on
# any number of ranks.
#   scripts/train-distributed.sh 2 vte --config configs/pipeline_hopper.pbtxt \
#     --dataset data/hopper.h5 --love ~/vte-runs/pipeline_hopper/love --out DIR
# Environment: MASTER_PORT (default 29500), VTE_DIST_LOGS (default
# $VTE_RUNS/dist-logs, VTE_RUNS default ~/vte-runs), BUILD_DIR.
set -euo pipefail
n=${1:?usage: train-distributed.sh N <vte-trainer stage> [flags]}
shift
[ "$#" -gt 0 ] || { echo "train-distributed: no stage given" >&2; exit 2; }
case "$n" in '' | *[!0-9]* | 0) echo "train-distributed: N must be a positive integer, got '$n'" >&2; exit 2 ;; esac
here=$(cd "$(dirname "$0")/.." && pwd)
trainer=${BUILD_DIR:-$here/build}/trainer/vte-trainer
[ -x "$trainer" ] || { echo "train-distributed: $trainer is not built (scripts/build.sh)" >&2; exit 2; }
logs=${VTE_DIST_LOGS:-${VTE_RUNS:-$HOME/vte-runs}/dist-logs}
mkdir -p "$logs"
export MASTER_ADDR=${MASTER_ADDR:-127.0.0.1} MASTER_PORT=${MASTER_PORT:-29500}
export WORLD_SIZE=$n OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
pids=()
stop_all() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap 'stop_all; exit 130' INT TERM
for ((r = 0; r < n; r++)); do
  if [ "$r" -eq 0 ]; then
    RANK=0 LOCAL_RANK=0 "$trainer" "$@" &
  else
    RANK=$r LOCAL_RANK=$r "$trainer" "$@" --quiet > "$logs/rank$r.log" 2>&1 &
  fi
  pids+=($!)
done
# the first rank to fail stops the rest
rc=0
remaining=$n
while [ "$remaining" -gt 0 ]; do
  set +e
  wait -n "${pids[@]}"
  code=$?
  set -e
  remaining=$((remaining - 1))
  if [ "$code" -ne 0 ] && [ "$rc" -eq 0 ]; then
    rc=$code
    echo "train-distributed: a rank exited with $code; stopping the others (logs in $logs)" >&2
    stop_all
  fi
done
exit "$rc"
