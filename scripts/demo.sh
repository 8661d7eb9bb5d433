#!/usr/bin/env bash
# The main job on the shipped defaults: installs dependencies, builds, and
# runs a short rollout in each environment, printing its return.
# (Later stages extend it: serve the shipped bundles and drive rollouts
# through the client.)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
"$here/scripts/build.sh"
for env in Hopper-v4 Walker2d-v4 HalfCheetah-v4; do
  "$build/trainer/vte-trainer" env-info "$env" --seed 0
done
