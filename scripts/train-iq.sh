#!/usr/bin/env bash
# Trains (or resumes) conditional IQ-Learn runs one after another, then
# records each finished one: the full imitation protocol on its final actor
# (imitation-eval --run), its training curve data, config and plots under
# docs/imitation_runs/<env>.<method>-iq and docs/figures; the same protocol
# on the actor iq-select chooses on validation demonstrations under
# <env>.<method>-iqsel; and the summary table in docs/results.md. One torch
# and one OpenBLAS thread per run; state in $VTE_RUNS (default ~/vte-runs),
# so a killed run continues from its newest checkpoint when the same command
# is given again. Run two of these (each with its own list) to use both
# cores.
#   scripts/train-iq.sh walker2d:known-abl hopper:vte-mlp halfcheetah:vte@5 ...
# method: vte (the bundle's embedding), known-abl (the one-hot true level)
# or vte-mlp (the VTE-MLP baseline's embedding); @N picks bundle version N
# (models/<env>/N, or artifacts/baselines/<env>-vte-mlp/N; default 1), @DIR
# a bundle folder (halfcheetah:vte@models/halfcheetah/6). VTE_IQ_STEPS=N
# overrides the config's total_steps (a finished run given a larger N
# continues). A run with no checkpoints in $VTE_RUNS but a committed
# milestone (artifacts/milestones/iq/<env>.<method>/, see `vte-trainer
# milestone`) warm-starts from it.
# Started with setsid, each queue gets its own scheduler autogroup, across
# which nice does not apply: a niced build beside two queues still takes a
# third of the CPU unless /proc/sys/kernel/sched_autogroup_enabled is 0.
set -euo pipefail
[ $# -gt 0 ] || { sed -n 2,22p "$0"; exit 2; }
here=$(cd "$(dirname "$0")/.." && pwd)
runs=${VTE_RUNS:-$HOME/vte-runs}
build=${BUILD_DIR:-$here/build}
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
mkdir -p "$runs/bin"
cd "$here"

for job in "$@"; do
  env_name=${job%%:*} method=${job#*:} version=1
  if [[ $method == *@* ]]; then version=${method#*@} method=${method%@*}; fi
  case $env_name in
    hopper) env_id=Hopper-v4;;
    walker2d) env_id=Walker2d-v4;;
    halfcheetah) env_id=HalfCheetah-v4;;
    *) echo "train-iq.sh: unknown environment '$env_name' in '$job'" >&2
       exit 2;;
  esac
  case $method in
    vte) bundle=models/$env_name/$version cond=embedding out=$runs/iq_$env_name
         what="VTE embedding" figure=iq_$env_name;;
    known-abl) bundle=models/$env_name/$version cond=one_hot_level
         out=$runs/iq_known_$env_name what="Known-Abl: one-hot true level"
         figure=iq_${env_name}_known_abl;;
    vte-mlp) bundle=artifacts/baselines/$env_name-vte-mlp/$version cond=embedding
         out=$runs/iq_mlp_$env_name what="VTE-MLP embedding"
         figure=iq_${env_name}_vte_mlp;;
    *) echo "train-iq.sh: unknown method '$method' in '$job'" >&2; exit 2;;
  esac
  [[ $version == */* ]] && bundle=$version
  [ -f "$bundle/manifest.pbtxt" ] || {
    echo "train-iq.sh: no bundle $bundle (for '$job')" >&2; exit 2; }
  # a private copy, so rebuilding the work tree never touches a running job
  # (renamed into place: a job still running the old copy keeps its file)
  bin=$runs/bin/vte-trainer-iq-$env_name-$method
  cp "$build/trainer/vte-trainer" "$bin.tmp" && mv "$bin.tmp" "$bin"
  resume=()
  [ -d "$out/checkpoints" ] && resume=(--resume)
  [ -n "${VTE_IQ_STEPS:-}" ] && resume+=(--total_steps "$VTE_IQ_STEPS")
  # without checkpoints (a new machine), a committed milestone of the run
  # (vte-trainer milestone save --kind iq) continues it with an empty replay
  # buffer; iq-learn uses it only while the run has no checkpoint of its own
  milestone=$("$bin" milestone restore --kind iq --name "$env_name.$method" \
    --runs "$runs")
  [ -n "$milestone" ] && resume+=(--warm_start "$milestone")
  echo "== iq-learn $env_name ($what) -> $out"
  "$bin" iq-learn --config "configs/iq_learn_$env_name.pbtxt" \
    --bundle "$bundle" --dataset "data/$env_name.h5" --out "$out" \
    --conditioning "$cond" "${resume[@]}"

  record=docs/imitation_runs/$env_name.$method-iq
  steps=$(sed -n 's/^total_steps: *//p' "$out/config.pbtxt")
  label=$(awk -v n="$steps" 'BEGIN {
    if (n % 1000000 == 0) print n / 1000000 "M"; else print n / 1000 "k" }')
  echo "== imitation-eval of the final actor -> $record"
  "$bin" imitation-eval --run "$out" --dataset "data/$env_name.h5" \
    --out "$record" \
    --title "$env_id: conditional IQ-Learn ($what), final actor ($label steps)"
  cp "$out/eval.csv" "$record/training_eval.csv"
  cp "$out/config.pbtxt" "$out/run.pbtxt" "$record/"
  cp "$out/returns.svg" "docs/figures/${figure}_returns.svg"
  cp "$out/imitation_error.svg" "docs/figures/${figure}_imitation_error.svg"

  # the actor chosen on validation demonstrations (training episodes), by
  # the same full protocol
  echo "== iq-select on validation demonstrations, then its imitation-eval"
  "$bin" iq-select --run "$out" --dataset "data/$env_name.h5"
  "$bin" imitation-eval --run "$out" --dataset "data/$env_name.h5" \
    --actor "$out/selected_policy.pt" --out "$record"sel \
    --title "$env_id: conditional IQ-Learn ($what), the actor chosen on validation demos"
  cp "$out/actor_selection.csv" "$record"sel/
  "$bin" imitation-summary
done
