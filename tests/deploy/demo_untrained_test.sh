#!/usr/bin/env bash
# scripts/demo.sh end to end on an untrained (tiny, real) Hopper bundle, with
# demonstrations collected from level policies that `vte-trainer pick-levels`
# picks from the committed SAC milestone: the table has one row per level,
# walker2d (no bundle) is skipped with a message, the metrics are scraped,
# the server stops cleanly, and a second run reuses the demonstrations.
#   demo_untrained_test.sh <source dir> <build dir> <vte-trainer>
# Exit 77 (skipped) without the SAC milestone.
set -euo pipefail
source_dir=$1 build_dir=$2 trainer=$3
work=$(mktemp -d "${TMPDIR:-/tmp}/vte-demo-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
# the committed Hopper milestone, where the training scripts find it
milestone=$(cd "$source_dir" && "$trainer" milestone restore --kind sac \
  --name hopper --runs "$work/runs" 2>/dev/null)
if [ -z "$milestone" ] || [ ! -f "$milestone/eval.csv" ]; then
  echo "SKIP: no committed SAC milestone of hopper to pick level policies from"
  exit 77
fi
fail() { echo "FAIL: $*" >&2; exit 1; }

"$trainer" untrained-bundle --env hopper --out "$work/models" --version 3 >/dev/null
OPENBLAS_NUM_THREADS=1 "$trainer" pick-levels --run "$milestone" \
  --targets low=409,medium=885,expert=3207 --episodes 3 --max_band 0.5 \
  --out "$work/sac/hopper" >/dev/null

run_demo() {
  BUILD_DIR=$build_dir VTE_DEMO_BUILD=0 VTE_DEMO_MODELS=$work/models \
    VTE_DEMO_POLICIES=$work/sac VTE_DEMO_DATA=$work/data \
    VTE_DEMO_ENVS="hopper walker2d" VTE_DEMO_EPISODES=1 \
    "$source_dir/scripts/demo.sh" >"$work/out.txt" 2>"$work/err.txt"
}
check_run() {
  cat "$work/out.txt"
  grep -q "no shipped bundle for walker2d" "$work/err.txt" || fail "walker2d not skipped"
  for level in low medium expert; do
    grep -Eq "^hopper +$level +3 +-?[0-9.]+ +-?[0-9.]+ \+- [0-9.]+ +[0-9.]+ %$" "$work/out.txt" ||
      fail "no table row for hopper $level"
  done
  [ "$(grep -c '^hopper ' "$work/out.txt")" -eq 3 ] || fail "not 3 hopper rows"
  grep -q 'vte_requests_total{.*method="Act".*model="hopper"' "$work/out.txt" ||
    grep -q 'vte_requests_total{.*model="hopper".*method="Act"' "$work/out.txt" ||
    fail "no scraped Act request counter"
  grep -q "vte-server stopped cleanly" "$work/out.txt" || fail "server not stopped cleanly"
}

rc=0; run_demo || rc=$?
[ $rc -eq 0 ] || { cat "$work/out.txt" "$work/err.txt"; fail "demo.sh exited with $rc"; }
check_run
grep -q "collecting one held-out demonstration per level of hopper" "$work/err.txt" ||
  fail "demonstrations were not collected"
[ -f "$work/data/demos_hopper.h5" ] || fail "no demonstration file"

rc=0; run_demo || rc=$?
[ $rc -eq 0 ] || { cat "$work/out.txt" "$work/err.txt"; fail "second demo.sh exited with $rc"; }
check_run
if grep -q "collecting" "$work/err.txt"; then fail "demonstrations collected again"; fi
echo "PASS"
