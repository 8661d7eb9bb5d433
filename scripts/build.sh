#!/usr/bin/env bash
# Configures and builds vte (Release with debug info) into $BUILD_DIR
# (default ./build), installing the Debian dependencies first if missing.
# VTE_BUILD_TARGETS (space-separated) builds only those targets, e.g. the
# three programs for the Docker image or scripts/demo.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
"$here/scripts/install-deps.sh"
jobs=${VTE_BUILD_JOBS:-$(nproc)}
targets=()
for t in ${VTE_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j "$jobs" "${targets[@]}"
