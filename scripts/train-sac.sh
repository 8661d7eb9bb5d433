#!/usr/bin/env bash
# Trains (or resumes) the SAC data policy of one environment in the
# background-friendly way: one torch + one OpenBLAS thread, state kept in
# $VTE_RUNS (default ~/vte-runs) outside the work tree, resumed from the newest
# complete checkpoint after any interruption. Without one (a fresh machine)
# the run continues from its committed milestone, if any; save a new one with
# `vte-trainer milestone save --kind sac --run <env>` and commit it.
#   scripts/train-sac.sh hopper [extra vte-trainer flags]
#   scripts/train-sac.sh walker2d_seed2   (configs/sac_walker2d_seed2.pbtxt)
set -euo pipefail
env_name=${1:?usage: train-sac.sh <run: a configs/sac_<run>.pbtxt> [flags]}
shift
here=$(cd "$(dirname "$0")/.." && pwd)
runs=${VTE_RUNS:-$HOME/vte-runs}
build=${BUILD_DIR:-$here/build}
mkdir -p "$runs/bin"
# run a private copy so rebuilding the work tree never touches a running job
cp "$build/trainer/vte-trainer" "$runs/bin/vte-trainer-sac-$env_name"
# a committed milestone (networks without the replay buffer) lets a fresh
# machine continue where training stopped elsewhere; vte-trainer sac uses it
# only while the run has no checkpoint of its own
warm=()
milestone=$(cd "$here" && "$build/trainer/vte-trainer" milestone restore \
  --kind sac --name "$env_name" --runs "$runs")
[ -n "$milestone" ] && warm=(--warm_start "$milestone")
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
exec "$runs/bin/vte-trainer-sac-$env_name" sac --config "$here/configs/sac_$env_name.pbtxt" \
  --out "$runs/sac_$env_name" --resume "${warm[@]}" "$@"
