#!/usr/bin/env bash
# Reproduces one environment's shipped artefacts from nothing, stage by
# stage, with the project's own tools. Every stage resumes after an
# interruption (re-run the same command) and a finished stage is skipped, so
# the script can be run again and again on a machine that is stopped often.
#
#   scripts/reproduce.sh <env> [--from STAGE] [--only STAGE]
#
# Stages, in order (state outside the tree in $VTE_RUNS, default ~/vte-runs):
#   sac       SAC data policy                 scripts/train-sac.sh (hours)
#   levels    low / medium / expert policies  vte-trainer pick-levels -> artifacts/level-policies/<env>
#   data      300 + 10 episodes per level     scripts/make-datasets.sh -> data/<env>.h5
#   models    LOVE -> VTE -> heads, baselines scripts/train-models.sh --baselines -> models/<env>/<v>,
#                                             artifacts/baselines/<env>-<baseline>/<v>
#   index     search index                    vte-trainer index (publishes version N+1)
#   ood       OOD score calibration           vte-trainer ood-eval --calibrate (version N+1)
#   policy    Act: cloned on the embeddings   vte-trainer bc-policy, chosen on validation demos
#   eval      the results page's tables       vte-trainer eval -> docs/results/<env>.md
#
# The level targets are the paper's dataset returns, or for a task the paper
# gives none for, derived from the SAC run (docs/method.md section 2); seeds
# are the configs' (configs/*_<env>.pbtxt).
set -euo pipefail
usage="usage: reproduce.sh <hopper|walker2d|halfcheetah|pusher> [--from STAGE] [--only STAGE]"
env_name=${1:?$usage}
shift
stages=(sac levels data models index ood policy eval)
from=sac only=
while [ $# -gt 0 ]; do
  case "$1" in
    --from) from=${2:?$usage}; shift 2 ;;
    --only) only=${2:?$usage}; shift 2 ;;
    *) echo "$usage" >&2; exit 2 ;;
  esac
done
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
runs=${VTE_RUNS:-$HOME/vte-runs}
trainer="$build/trainer/vte-trainer"
[ -x "$trainer" ] || "$here/scripts/build.sh"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
cd "$here"

# Per-environment choices, each explained in docs/method.md section 2: the
# level targets (empty: 1/4 and 1/2 of the way from a random policy to the
# run's steadiest best, for a task the paper gives no returns for), the
# pick-levels weights, extra SAC runs evaluated more often early on, and the
# SAC actor the OOD study uses.
sac_runs=("$env_name")
case "$env_name" in
  hopper) targets=low=409,medium=885,expert=3207; pick_flags=(--std_weight 1)
          ood_actor=actor-0000185000.pt ;;
  walker2d) targets=low=3064,medium=4360,expert=5912; pick_flags=(--std_weight 1)
            ood_actor=actor-0000700000.pt ;;
  halfcheetah) targets=low=2403,medium=4198,expert=6322
               pick_flags=(--std_weight 1 --det_weight 1)
               ood_actor=actor-0000070000.pt ;;
  pusher) targets= pick_flags=(--std_weight 1) sac_runs=(pusher pusher_start)
          ood_actor=actor-0000240000.pt ;;
  *) echo "reproduce: no settings for $env_name; $usage" >&2; exit 2 ;;
esac

latest() {  # the newest version folder of a model, or nothing
  ls -d "models/$1"/[0-9]* 2>/dev/null | sort -V | tail -1
}
wants() {  # whether stage $1 runs under --from / --only
  [ -n "$only" ] && { [ "$1" = "$only" ]; return; }
  local s started=0
  for s in "${stages[@]}"; do
    [ "$s" = "$from" ] && started=1
    [ "$s" = "$1" ] && return $((1 - started))
  done
  return 1
}
stage() { echo "== reproduce $env_name: $1"; }

if wants sac; then
  stage sac
  for run in "${sac_runs[@]}"; do scripts/train-sac.sh "$run"; done
fi
if wants levels; then
  stage levels
  if [ -f "artifacts/level-policies/$env_name/expert/manifest.pbtxt" ]; then
    echo "artifacts/level-policies/$env_name exists; skipped"
  else
    run_dirs=$(printf "$runs/sac_%s," "${sac_runs[@]}")
    "$trainer" pick-levels --run "${run_dirs%,}" ${targets:+--targets "$targets"} \
      "${pick_flags[@]}" --out "artifacts/level-policies/$env_name"
  fi
fi
if wants data; then
  stage data
  if [ -f "data/$env_name.h5" ]; then
    echo "data/$env_name.h5 exists; skipped"
  else
    scripts/make-datasets.sh "$env_name"
  fi
fi
if wants models; then
  stage models
  scripts/train-models.sh "$env_name" --baselines
fi
if wants index; then
  stage index
  "$trainer" index --bundle "$(latest "$env_name")" --dataset "data/$env_name.h5"
fi
if wants ood; then
  stage ood
  "$trainer" ood-eval --bundle "$(latest "$env_name")" --dataset "data/$env_name.h5" \
    --out "$runs/ood_$env_name" --episodes 30 --seed 0 \
    --sac_actor "artifacts/milestones/sac/$env_name/actors/$ood_actor" \
    --policies "artifacts/level-policies/$env_name" --mass_scale 1.5 --calibrate
fi
if wants policy; then
  stage policy
  "$trainer" bc-policy --bundle "$(latest "$env_name")" --dataset "data/$env_name.h5" \
    --work_dir "$runs/bcsel_$env_name" --steps 100000 --select_every 10000 \
    --validation_demos 10
fi
if wants eval; then
  stage eval
  "$trainer" eval --env "$env_name"
fi
