#!/usr/bin/env bash
# Memory and CPU footprint of vte-server (the figures behind the resources
# of deploy/k8s/deployment.yaml): three untrained bundles at the full size of
# configs/pipeline_<env>.pbtxt, served with deploy/server.pbtxt, then
# vte-client bench load; prints the resident set (VmRSS, peak VmHWM) after
# each phase and the server's CPU seconds per wall second.
#   bench/server_footprint.sh        # after building vte-server, vte-client
#                                    # and vte-trainer
# The last phase is the worst case the limits allow: every worker embedding
# a largest call (limits.max_trajectories_per_call x max_steps_per_trajectory).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
work=$(mktemp -d "${TMPDIR:-/tmp}/vte-footprint.XXXXXX")
pid=
cleanup() {
  if [ -n "$pid" ]; then kill -KILL "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

for env in hopper walker2d halfcheetah; do
  "$build/trainer/vte-trainer" untrained-bundle --config "$here/configs/pipeline_$env.pbtxt" \
    --out "$work/models" --version 1 >/dev/null
  echo "models { name: \"$env\" }" >>"$work/models/models.pbtxt"
done
echo "bundles: $(du -sh "$work/models/hopper/1" | cut -f1) each (hopper)"

"$build/server/vte-server" --config "$here/deploy/server.pbtxt" --model_repository "$work/models" \
  --listen_address 127.0.0.1:0 --metrics_address 127.0.0.1:0 --admin_address 127.0.0.1:0 \
  --port_file "$work/ports" \
  2>"$work/server.log" &
pid=$!
until [ -f "$work/ports" ]; do
  kill -0 "$pid" 2>/dev/null || { cat "$work/server.log" >&2; exit 1; }
  sleep 0.2
done
address=127.0.0.1:$(sed -n 's/^grpc_port=//p' "$work/ports")
workers=$(sed -n 's/^worker_threads: *\([0-9]*\).*/\1/p' "$here/deploy/server.pbtxt")
max_traj=$(sed -n 's/^ *max_trajectories_per_call: *\([0-9]*\).*/\1/p' "$here/deploy/server.pbtxt")
max_steps=$(sed -n 's/^ *max_steps_per_trajectory: *\([0-9]*\).*/\1/p' "$here/deploy/server.pbtxt")

memory() {
  awk '/^VmRSS/{r=$2} /^VmHWM/{h=$2} END{printf "rss %d MiB, peak %d MiB", r/1024, h/1024}' "/proc/$pid/status"
}
cpu_seconds() { awk '{printf "%.2f", ($14 + $15) / 100}' "/proc/$pid/stat"; }
phase() {
  local name=$1
  shift
  local c0 t0 c1 t1
  c0=$(cpu_seconds) t0=$(date +%s.%N)
  "$build/client/vte-client" bench --server "$address" "$@" | sed 's/^/  /'
  c1=$(cpu_seconds) t1=$(date +%s.%N)
  printf '%-44s %s, %.2f cores\n' "$name" "$(memory)" "$(echo "($c1 - $c0) / ($t1 - $t0)" | bc -l)"
}

printf '%-44s %s\n' "loaded and warmed up, idle" "$(memory)"
phase "act, 1 state, 8 in flight" --model hopper --rpc act --concurrency 8 --duration 20 --warmup 1
phase "act, 256 states, 8 in flight" --model halfcheetah --rpc act --states 256 --concurrency 8 --duration 10 --warmup 1
phase "embed, 1 x 1000 steps, 4 in flight" --model walker2d --rpc embed --steps 1000 --concurrency 4 --duration 20 --warmup 1
phase "embed, $max_traj x $max_steps steps, $workers in flight" --model walker2d --rpc embed \
  --trajectories "$max_traj" --steps "$max_steps" --concurrency "$workers" --warmup 0 --duration 90 --timeout 300
kill -TERM "$pid"
wait "$pid"
pid=
