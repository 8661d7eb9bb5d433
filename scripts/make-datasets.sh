#!/usr/bin/env bash
# Regenerates the three-level datasets data/<env>.h5 from the shipped SAC
# level policies in artifacts/level-policies/<env>/{low,medium,expert}/, deterministically
# (seed 0, 10 environments stepped together): 300 training episodes and 10
# held-out demonstrations per level, each kept only if its return lies in
# its level's band (see the policy manifests).
#   scripts/make-datasets.sh [task ...]   (default: every task with level
#   policies under artifacts/level-policies/)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
[ -x "$build/trainer/vte-trainer" ] || "$here/scripts/build.sh"
envs=("$@")
if [ ${#envs[@]} -eq 0 ]; then
  mapfile -t envs < <(cd "$here/artifacts/level-policies" && ls -d -- */ | tr -d /)
fi
mkdir -p "$here/data"
for env in "${envs[@]}"; do
  if [ ! -f "$here/artifacts/level-policies/$env/expert/manifest.pbtxt" ]; then
    echo "make-datasets: no shipped level policies for $env yet (artifacts/level-policies/$env); skipping" >&2
    continue
  fi
  start=$(date +%s)
  OPENBLAS_NUM_THREADS=1 "$build/trainer/vte-trainer" collect --env "$env" \
    --policies "$here/artifacts/level-policies/$env" --episodes 300 --demos 10 --seed 0 --num_envs 10 \
    --out "$here/data/$env.h5"
  echo "make-datasets: $env took $(( $(date +%s) - start )) s"
done
