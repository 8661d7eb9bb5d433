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
    # runs started by an older binary have checkpoints but no milestone:
    # derive one from the newest checkpoint (drop the replay buffer entry)
    ckpt=$(ls -d "$run"/checkpoints/ckpt-[0-9]* 2>/dev/null | grep -v '\.tmp$' | sort | tail -1 || true)
    [ -n "$ckpt" ] || continue
    src=$(mktemp -d)
    cp "$ckpt/agent.pt" "$src/"
    python3 - "$ckpt/state.pbtxt" "$src/state.pbtxt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
def drop_block(text, name, must_contain=None):
    out, i = [], 0
    pattern = re.compile(r'^%s \{\n' % name, re.M)
    while True:
        m = pattern.search(text, i)
        if not m:
            out.append(text[i:]); break
        depth, j = 1, m.end()
        while depth:
            if text[j] == '{': depth += 1
            elif text[j] == '}': depth -= 1
            j += 1
        block = text[m.start():j]
        out.append(text[i:m.start()])
        if must_contain is not None and must_contain not in block:
            out.append(block)
        i = j + 1 if j < len(text) and text[j] == '\n' else j
    return ''.join(out)
text = drop_block(text, 'env')
text = drop_block(text, 'files', 'replay.bin')
open(sys.argv[2], 'w').write(text)
PY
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
