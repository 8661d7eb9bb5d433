#!/usr/bin/env bash
# Copies each SAC run's newest milestone (networks + optimiser state, no
# replay buffer, ~3 MB) from $VTE_RUNS (default ~/vte-runs) into
# models/sac_milestones/<env>/ so that it can be committed and a fresh machine
# can warm-start training (scripts/train-sac.sh picks it up).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
runs=${VTE_RUNS:-$HOME/vte-runs}
for run in "$runs"/sac_*/; do
  env_name=$(basename "$run"); env_name=${env_name#sac_}
  src="$run/milestone"
  [ -f "$src/state.pbtxt" ] || continue
  dst="$here/models/sac_milestones/$env_name"
  mkdir -p "$dst"
  cp "$src/agent.pt" "$src/state.pbtxt" "$dst/"
  cp "$run/eval.csv" "$dst/eval.csv"
  [ -f "$run/learning_curve.svg" ] && cp "$run/learning_curve.svg" "$dst/"
  step=$(grep -m1 '^step:' "$dst/state.pbtxt" | awk '{print $2}')
  echo "saved $env_name milestone at step $step -> $dst"
done
