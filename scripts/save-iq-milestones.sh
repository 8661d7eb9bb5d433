#!/usr/bin/env bash
# Copies each conditional IQ-Learn run's milestone (the newest checkpoint's
# networks and optimiser state without its replay buffer, with the run's
# config, run info, conditioning and evaluation log; ~4 MB) from $VTE_RUNS
# (default ~/vte-runs) into artifacts/milestones/iq/<env>.<method>/, so that it
# can be committed and scripts/train-iq.sh on a fresh machine continues the
# run from it instead of starting over.
#   scripts/save-iq-milestones.sh [run folder ...]   (default: every iq_* run)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
runs=${VTE_RUNS:-$HOME/vte-runs}
dirs=("$@")
[ ${#dirs[@]} -gt 0 ] || dirs=("$runs"/iq_*/)
for run in "${dirs[@]}"; do
  run=${run%/}
  name=$(basename "$run")
  case $name in
    iq_known_*) method=known-abl env_name=${name#iq_known_};;
    iq_mlp_*) method=vte-mlp env_name=${name#iq_mlp_};;
    iq_*) method=vte env_name=${name#iq_};;
    *) echo "save-iq-milestones: $run is not an iq_* run folder" >&2; exit 2;;
  esac
  if [ ! -f "$run/milestone/state.pbtxt" ]; then
    echo "save-iq-milestones: $run has no milestone yet (resume it once" \
         "with the current vte-trainer to write one)" >&2
    continue
  fi
  dst=$here/artifacts/milestones/iq/$env_name.$method
  mkdir -p "$(dirname "$dst")"
  rm -rf "$dst.tmp"
  cp -r "$run/milestone" "$dst.tmp"
  rm -rf "$dst"
  mv "$dst.tmp" "$dst"
  step=$(sed -n 's/^step: *//p' "$dst/state.pbtxt")
  echo "$dst: step $step ($(du -sh "$dst" | cut -f1))"
done
