#!/usr/bin/env bash
# Copies each representation pipeline run in $VTE_RUNS (default ~/vte-runs)
# into models/pipeline_milestones/<env>/ so that it can be committed and a
# fresh machine continues it instead of starting over (scripts/train-models.sh
# restores a milestone when its run folder is missing). Kept per stage: the
# finished outputs (logs, plots, weights, manifests) and only the newest
# checkpoint of an unfinished stage; pipeline.pbtxt says which stages ended.
#   scripts/save-pipeline-milestones.sh [hopper walker2d halfcheetah]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
runs=${VTE_RUNS:-$HOME/vte-runs}
envs=("$@")
[ ${#envs[@]} -gt 0 ] || envs=(hopper walker2d halfcheetah)
for env in "${envs[@]}"; do
  run="$runs/pipeline_$env"
  [ -d "$run" ] || continue
  dst="$here/models/pipeline_milestones/$env"
  rm -rf "$dst.tmp"
  mkdir -p "$dst.tmp"
  [ -f "$run/pipeline.pbtxt" ] && cp "$run/pipeline.pbtxt" "$dst.tmp/"
  for stage in "$run"/*/; do
    name=$(basename "$stage")
    mkdir -p "$dst.tmp/$name"
    find "$stage" -maxdepth 1 -type f ! -name '*.tmp*' -exec cp {} "$dst.tmp/$name/" \;
    # finished stages need no checkpoint; an unfinished one keeps its newest
    if ! grep -q "key: \"$name\"" "$run/pipeline.pbtxt" 2>/dev/null; then
      newest=$(ls -d "$stage"checkpoints/ckpt-* 2>/dev/null | grep -v '\.tmp' | sort | tail -1 || true)
      if [ -n "$newest" ]; then
        mkdir -p "$dst.tmp/$name/checkpoints"
        cp -r "$newest" "$dst.tmp/$name/checkpoints/"
      fi
    fi
  done
  rm -rf "$dst"
  mv "$dst.tmp" "$dst"
  echo "saved $run -> $dst ($(du -sh "$dst" | cut -f1))"
done
