#!/usr/bin/env bash
# The test command: installs dependencies, builds, runs every test (CTest
# labels: unit, integration, slow; pass e.g. `-L unit` to run one label).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
"$here/scripts/build.sh"
cd "$build"
ctest --output-on-failure -j "${VTE_TEST_JOBS:-2}" "$@"
