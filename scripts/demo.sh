#!/usr/bin/env bash
# The main job on the shipped defaults. Installs the dependencies and builds
# the three programs (scripts/build.sh), serves the shipped bundles
# models/<env>/<version>/ with vte-server, waits for health, and for every
# environment and level drives a rollout through vte-client from a held-out
# demonstration, printing the demonstration's return beside the achieved
# one; then scrapes the metrics endpoint once and stops the server with
# SIGTERM (it drains and exits 0).
#
# Demonstrations: data/demos_<env>.h5 (one per level, outside git), made
# when missing from the shipped SAC level policies artifacts/level-policies/<env>/<level>/
# with collection seed 1 (the training datasets use seed 0, so these
# episodes are held out).
#
# Exit: 0 done, 1 a step failed, 77 no environment has a shipped bundle.
# Settings (environment): VTE_DEMO_ENVS (default: the names
# models/models.pbtxt serves, else every <env>/ folder of VTE_DEMO_MODELS),
# VTE_DEMO_EPISODES (rollout episodes per level, 3), BUILD_DIR; for tests:
# VTE_DEMO_BUILD=0 (use the built programs as they are), VTE_DEMO_MODELS
# (folder of the <env>/<version>/ bundles), VTE_DEMO_POLICIES (of the
# <env>/<level>/ SAC policies), VTE_DEMO_DATA (of the demonstration files).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$here/build}
models=${VTE_DEMO_MODELS:-$here/models}
policies=${VTE_DEMO_POLICIES:-$here/artifacts/level-policies}
data=${VTE_DEMO_DATA:-$here/data}
episodes=${VTE_DEMO_EPISODES:-3}
if [ -n "${VTE_DEMO_ENVS:-}" ]; then
  read -r -a envs <<<"$VTE_DEMO_ENVS"
elif [ -f "$models/models.pbtxt" ]; then
  mapfile -t envs < <(sed -n 's/^models { name: "\([^"]*\)".*/\1/p' "$models/models.pbtxt")
else
  mapfile -t envs < <(cd "$models" && ls -d -- */ 2>/dev/null | tr -d /)
fi
levels=(low medium expert)

say() { echo "demo: $*" >&2; }

if [ "${VTE_DEMO_BUILD:-1}" != 0 ]; then
  VTE_BUILD_TARGETS="vte-trainer vte-server vte-client" "$here/scripts/build.sh"
fi
trainer=$build/trainer/vte-trainer
server=$build/server/vte-server
client=$build/client/vte-client
for p in "$trainer" "$server" "$client"; do
  [ -x "$p" ] || { say "$p is missing (build it: scripts/build.sh)"; exit 1; }
done

# the environments with a shipped bundle: a numeric version folder holding
# a manifest
served=()
for env in "${envs[@]}"; do
  if compgen -G "$models/$env/[0-9]*/manifest.pbtxt" >/dev/null; then
    served+=("$env")
  else
    say "no shipped bundle for $env ($models/$env/<version>/); skipping it"
  fi
done
if [ ${#served[@]} -eq 0 ]; then
  say "no shipped bundle for any of ${envs[*]}: nothing to serve"
  exit 77
fi

# demonstrations: one per level, regenerated from the SAC level policies
mkdir -p "$data"
demo_envs=()
for env in "${served[@]}"; do
  demos=$data/demos_$env.h5
  if [ ! -f "$demos" ]; then
    if [ ! -f "$policies/$env/expert/manifest.pbtxt" ]; then
      say "no $demos and no SAC level policies to make it ($policies/$env/<level>/); skipping $env"
      continue
    fi
    say "collecting one held-out demonstration per level of $env -> $demos"
    OPENBLAS_NUM_THREADS=1 "$trainer" collect --env "$env" --policies "$policies/$env" \
      --episodes 0 --demos 1 --seed 1 --num_envs 3 --out "$demos.tmp" >&2
    mv "$demos.tmp" "$demos"
  fi
  demo_envs+=("$env")
done
if [ ${#demo_envs[@]} -eq 0 ]; then
  say "no demonstrations for any served environment"
  exit 1
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/vte-demo.XXXXXX")
server_pid=
stop_server() {
  [ -n "$server_pid" ] || return 0
  local pid=$server_pid rc=0
  server_pid=
  kill -TERM "$pid" 2>/dev/null || true
  wait "$pid" || rc=$?
  return $rc
}
cleanup() {
  if [ -n "$server_pid" ]; then
    kill -KILL "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# a repository config naming the bundle folders in place
mkdir -p "$work/repository"
for env in "${demo_envs[@]}"; do
  echo "models { name: \"$env\" base_path: \"$models/$env\" }"
done >"$work/repository/models.pbtxt"

# loopback, free ports (the config's 8500/8501/8502 may be taken)
"$server" --config "$here/deploy/server.pbtxt" --model_repository "$work/repository" \
  --listen_address 127.0.0.1:0 --metrics_address 127.0.0.1:0 --admin_address 127.0.0.1:0 \
  --port_file "$work/ports" 2>"$work/server.log" &
server_pid=$!
started=$(date +%s)
until [ -f "$work/ports" ]; do
  if ! kill -0 "$server_pid" 2>/dev/null; then
    server_pid=
    say "vte-server did not start:"; cat "$work/server.log" >&2; exit 1
  fi
  if [ $(($(date +%s) - started)) -gt 300 ]; then
    say "vte-server did not open its port within 300 s:"; cat "$work/server.log" >&2; exit 1
  fi
  sleep 0.2
done
grpc_port=$(sed -n 's/^grpc_port=//p' "$work/ports")
metrics_port=$(sed -n 's/^metrics_port=//p' "$work/ports")
address=127.0.0.1:$grpc_port
until "$client" health --server "$address" --timeout 2 >/dev/null 2>&1; do
  if [ $(($(date +%s) - started)) -gt 300 ]; then
    say "vte-server is not SERVING:"; cat "$work/server.log" >&2; exit 1
  fi
  sleep 0.2
done
say "vte-server serving ${demo_envs[*]} on $address (metrics :$metrics_port), up in $(($(date +%s) - started)) s"
"$client" models --server "$address" >&2

# one rollout per environment and level
rows=()
for env in "${demo_envs[@]}"; do
  for i in "${!levels[@]}"; do
    out=$work/rollout_${env}_$i.txt
    if ! "$client" rollout --server "$address" --model "$env" --demo "$data/demos_$env.h5:$i" \
      --episodes "$episodes" --seed 1000 >"$out" 2>&1; then
      say "rollout $env level $i failed:"; cat "$out" >&2; exit 1
    fi
    cat "$out" >&2
    # "demo <file>:<i>: level <name>, return <R>, length <T>"
    level=$(sed -n 's/^demo .*: level \([^,]*\), return .*/\1/p' "$out")
    demo_return=$(sed -n 's/^demo .*, return \([-0-9.]*\), length .*/\1/p' "$out")
    # "mean return <m> +- <s> over <n> episodes; demo return <R>; relative error <e> %"
    achieved=$(sed -n 's/^mean return \([-0-9.]*\) +- \([0-9.]*\) over.*/\1 +- \2/p' "$out")
    error=$(sed -n 's/.*relative error \([0-9.]*\) %.*/\1/p' "$out")
    version=$(sed -n 's/^model [^ ]* version \([0-9]*\) .*/\1/p' "$out")
    rows+=("$(printf '%-12s %-8s %8s %12s %20s %9s %%' "$env" "$level" "$version" \
      "$demo_return" "$achieved" "$error")")
  done
done

echo
printf '%-12s %-8s %8s %12s %20s %11s\n' env level version "demo return" "achieved return" "rel. error"
printf '%s\n' "${rows[@]}"
echo
echo "achieved: mean +- std over $episodes episode(s) of the served conditional policy"
echo "conditioned on the demonstration's embedding (vte-client rollout)"

# one scrape of the metrics endpoint
echo
echo "metrics (http://127.0.0.1:$metrics_port/metrics):"
metrics=$(curl -sf "http://127.0.0.1:$metrics_port/metrics")
grep -E '^vte_(requests_total|model_versions_loaded)\{' <<<"$metrics" | grep -v ' 0$' || true

if stop_server; then
  echo
  echo "vte-server stopped cleanly (SIGTERM, drained, exit 0)"
else
  rc=$?
  say "vte-server exited with $rc after SIGTERM:"; tail -20 "$work/server.log" >&2
  exit 1
fi
