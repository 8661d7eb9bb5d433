#!/usr/bin/env bash
# From a trajectory dataset to a served model in one command: trains LOVE,
# VTE and the heads on FILE (ours: from `vte-trainer import` or `collect`),
# exports the bundle as <models>/NAME/<version>/ and, with --serve, adds NAME
# to <models>/models.pbtxt so that vte-server serves it. The task comes from
# the file: a registered one trains with configs/pipeline_<task>.pbtxt, any
# other (custom/<name>, no simulator needed) with configs/pipeline_custom.pbtxt;
# --config overrides (its env is set to the file's task).
#   scripts/train-your-own.sh FILE NAME [--config FILE] [--models DIR] [--serve]
# Stage runs: $VTE_RUNS/pipeline_NAME (default ~/vte-runs); re-running the same
# command resumes them.
set -euo pipefail
usage="usage: train-your-own.sh FILE NAME [--config FILE] [--models DIR] [--serve]"
file=${1:?$usage}
name=${2:?$usage}
shift 2
config= models= serve=0
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=${2:?$usage}; shift 2 ;;
    --models) models=${2:?$usage}; shift 2 ;;
    --serve) serve=1; shift ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
done
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
runs=${VTE_RUNS:-$HOME/vte-runs}
models=${models:-$here/models}
trainer=$build/trainer/vte-trainer
[ -x "$trainer" ] || "$here/scripts/build.sh"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1

# the task: the first word of dataset-info's first line ("Hopper-v4: obs_dim ...")
task=$("$trainer" dataset-info "$file" | sed -n '1s/: obs_dim.*//p')
[ -n "$task" ] || { echo "train-your-own: cannot read $file" >&2; exit 2; }
alias=$(echo "$task" | tr 'A-Z' 'a-z' | sed 's/-v[0-9]*$//')
if [ -z "$config" ]; then
  config=$here/configs/pipeline_$alias.pbtxt
  [ -f "$config" ] || config=$here/configs/pipeline_custom.pbtxt
fi
mkdir -p "$runs/pipeline_$name"
run_config=$runs/pipeline_$name/config.pbtxt
sed "s|^\( *\)env: \"[^\"]*\"|\1env: \"$task\"|" "$config" >"$run_config"
echo "train-your-own: $file ($task) with $config -> $models/$name" >&2
cd "$here"
"$trainer" pipeline --env "$task" --config "$run_config" --dataset "$file" \
  --runs "$runs/pipeline_$name" --models "$models" --name "$name"
if [ "$serve" = 1 ]; then
  mkdir -p "$models"
  touch "$models/models.pbtxt"
  grep -q "name: \"$name\"" "$models/models.pbtxt" ||
    echo "models { name: \"$name\" }" >>"$models/models.pbtxt"
  echo "train-your-own: $name is in $models/models.pbtxt; vte-server --model_repository $models serves it" >&2
fi
