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
  if [ ! -f "$src/state.pbtxt" ]; then
    echo "save-sac-milestones: $run has no milestone yet (one is written at every checkpoint); skipped" >&2
    continue
  fi
  dst="$here/models/sac_milestones/$env_name"
  mkdir -p "$dst"
  cp "$src/agent.pt" "$src/state.pbtxt" "$dst/"
  cp "$run/eval.csv" "$run/config.pbtxt" "$dst/"
  # keep the evaluated actors near a level target (sampled-action return
  # within 25 %): a warm-started run only produces later, better actors, so
  # the low and medium candidates exist only here
  python3 - "$run" "$dst" "$env_name" <<'PY'
import csv, os, shutil, sys
run, dst, env = sys.argv[1:]
env = env.split("_")[0]  # a run of another seed: sac_walker2d_seed2
targets = {"hopper": [409.0, 885.3, 3206.8], "walker2d": [3064.2, 4359.6, 5912.2],
           "halfcheetah": [2402.9, 4197.6, 6321.9]}[env]
os.makedirs(os.path.join(dst, "actors"), exist_ok=True)
for row in csv.DictReader(open(os.path.join(run, "eval.csv"))):
    step, ret = int(float(row["step"])), float(row["sample_return_mean"])
    name = "actor-%010d.pt" % step
    src = os.path.join(run, "actors", name)
    if os.path.exists(src) and any(abs(ret - t) <= 0.25 * t for t in targets):
        shutil.copy(src, os.path.join(dst, "actors", name))
PY
  [ -f "$run/learning_curve.svg" ] && cp "$run/learning_curve.svg" "$dst/"
  step=$(grep -m1 '^step:' "$dst/state.pbtxt" | awk '{print $2}')
  echo "saved $env_name milestone at step $step -> $dst"
done
