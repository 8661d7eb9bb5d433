#!/usr/bin/env bash
# Trains and exports an environment's representation bundles from its
# dataset (data/<env>.h5, see scripts/make-datasets.sh) and regenerates its
# section of docs/results.md:
#   VTE            -> models/<env>/<version>/ (the model repository)
#   VTE-MLP        -> artifacts/baselines/<env>-vte-mlp/<version>/
#   skill pooling  -> artifacts/baselines/<env>-skill-pooling/<version>/
#   GCPC, GCPC-NR  -> artifacts/baselines/<env>-gcpc/<version>/,
#                     artifacts/baselines/<env>-gcpc-nr/<version>/
# Stage runs live in $VTE_RUNS/pipeline_<env> (default ~/vte-runs) and resume
# after an interruption: re-run the same command to continue. A fresh
# machine continues from the committed milestone of the runs (`vte-trainer
# milestone restore --kind pipeline`; save one with `vte-trainer milestone
# save --kind pipeline --run <env>` and commit it). VTE_NAME
# exports the VTE bundle under another name than <env> (an unserved one while
# it is evaluated against the served one).
#   scripts/train-models.sh hopper [--baselines]
#   VTE_NAME=hopper-candidate scripts/train-models.sh hopper --baselines
set -euo pipefail
env_name=${1:?usage: train-models.sh <task> [--baselines]}
baselines=${2:-}
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
runs_root=${VTE_RUNS:-$HOME/vte-runs}
runs=$runs_root/pipeline_$env_name
[ -x "$build/trainer/vte-trainer" ] || "$here/scripts/build.sh"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
cd "$here"
trainer=("$build/trainer/vte-trainer")
# a fresh machine continues from the committed milestone of the runs (copied
# into $runs when that folder is missing)
"${trainer[@]}" milestone restore --kind pipeline --name "$env_name" --runs "$runs_root"
vte_name=${VTE_NAME:-$env_name}
"${trainer[@]}" pipeline --env "$env_name" --runs "$runs" --name "$vte_name"
if [ "$baselines" = "--baselines" ]; then
  "${trainer[@]}" pipeline --env "$env_name" --runs "$runs" --baseline skill-pooling
  "${trainer[@]}" pipeline --env "$env_name" --runs "$runs" --baseline vte-mlp
  "${trainer[@]}" pipeline --env "$env_name" --runs "$runs" --baseline gcpc
  "${trainer[@]}" pipeline --env "$env_name" --runs "$runs" --baseline gcpc-nr
fi
"${trainer[@]}" eval --env "$env_name" --names "$(printf '%s,' "$vte_name" \
  "$env_name"-{vte-mlp,skill-pooling,gcpc,gcpc-nr} | sed 's/,$//')"
