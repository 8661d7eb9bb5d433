#!/usr/bin/env bash
# Builds the vte image from the Dockerfile with whatever engine this machine
# has, then smoke-tests it: vte-server from the image answers grpc.health.v1
# SERVING, one Embed and one Act, and exits cleanly on SIGTERM. Prints the
# image size and the bytes of models/ it carries.
#   scripts/image.sh [TAG]            (default vte:0.1.0)
#
# Engines, in order:
#   docker   when `docker info` reaches an engine: docker build, docker run.
#   podman   otherwise (Debian's podman). Builds with --isolation=chroot
#            --network=host, so it works where containers can be built but
#            not run; the smoke test then runs the server in a chroot of the
#            image's exported filesystem (root needed for chroot and mounts).
# Without a debian:bookworm base image in podman's store (and no registry
# to pull it from), one is made with `debootstrap --variant=minbase`, which
# is what the official image is, and tagged debian:bookworm and
# debian:bookworm-slim.
#
# Not part of .ci/run: it compiles the three programs once more. The output
# of its last run is recorded in deploy/README.md.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tag=${1:-vte:0.1.0}
work=${VTE_IMAGE_WORK:-$HOME/vte-image}
mkdir -p "$work"
log() { echo "image.sh: $*" >&2; }
die() { log "$*"; exit 1; }

# --- engine -----------------------------------------------------------------
engine=""
if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
  engine=docker
elif command -v podman >/dev/null; then
  engine=podman
else
  die "no container engine: install docker, or podman (apt-get install podman buildah debootstrap)"
fi
log "engine: $engine"

# podman's default ulimits ask for an nproc limit a restricted machine cannot
# grant; a private containers.conf gives ones it can (the file overrides
# /etc/containers/containers.conf only for this script's podman calls)
if [ "$engine" = podman ]; then
  export CONTAINERS_CONF="$work/containers.conf"
  cat >"$CONTAINERS_CONF" <<'EOF'
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]
EOF
fi

# --- base image ---------------------------------------------------------------
make_base_image() {
  command -v debootstrap >/dev/null || die "no debian:bookworm image and no debootstrap to make one"
  local root="$work/bookworm-rootfs"
  rm -rf "$root"
  log "debootstrap --variant=minbase bookworm -> $root"
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian >"$work/debootstrap.log"
  # the official image's package sources: the release, its updates and security
  rm -f "$root/etc/apt/sources.list"
  cat >"$root/etc/apt/sources.list.d/debian.sources" <<'EOF'
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
  tar -C "$root" -c . | podman import - debian:bookworm >/dev/null
  podman tag debian:bookworm debian:bookworm-slim
  rm -rf "$root"
}
if [ "$engine" = podman ]; then
  podman image exists debian:bookworm || podman pull -q docker.io/library/debian:bookworm >/dev/null 2>&1 ||
    make_base_image
  podman image exists debian:bookworm-slim || podman tag debian:bookworm debian:bookworm-slim
fi

# --- build ----------------------------------------------------------------------
start=$(date +%s)
if [ "$engine" = docker ]; then
  docker build -t "$tag" "$here"
else
  podman build --isolation=chroot --network=host -t "$tag" "$here"
fi
log "built $tag in $(($(date +%s) - start)) s"

# --- smoke test -------------------------------------------------------------------
models_served() {  # the names models.pbtxt serves
  sed 's/#.*//' "$here/models/models.pbtxt" | grep -o 'name: *"[^"]*"' | cut -d'"' -f2
}
grpc_port=18500
check_calls() {  # $1: how to run a program of the image
  local run=$1 ok=1
  for _ in $(seq 120); do
    $run vte-client health --server "127.0.0.1:$grpc_port" --timeout 2 >/dev/null 2>&1 && { ok=0; break; }
    sleep 1
  done
  [ $ok -eq 0 ] || die "health: not SERVING after 120 s"
  log "health: SERVING"
  local model
  model=$(models_served | head -1)
  $run vte-client bench --server "127.0.0.1:$grpc_port" --model "$model" --rpc embed \
    --steps 200 --concurrency 1 --duration 1 --warmup 0 || die "Embed failed"
  $run vte-client bench --server "127.0.0.1:$grpc_port" --model "$model" --rpc act \
    --concurrency 1 --duration 1 --warmup 0 || die "Act failed"
}
server_config() {  # the shipped config on the smoke test's ports
  sed -e "s/0.0.0.0:8500/127.0.0.1:$grpc_port/" -e 's/0.0.0.0:8501/127.0.0.1:18501/' \
    -e 's/127.0.0.1:8502/127.0.0.1:18502/' "$here/deploy/server.pbtxt"
}

if [ "$engine" = docker ]; then
  server_config >"$work/smoke.pbtxt"
  cid=$(docker run -d --network host -v "$work/smoke.pbtxt:/opt/vte/smoke.pbtxt:ro" "$tag" \
    vte-server --config smoke.pbtxt)
  check_calls "docker exec $cid"
  t0=$(date +%s.%N)
  docker stop -t 30 "$cid" >/dev/null
  rc=$(docker inspect -f '{{.State.ExitCode}}' "$cid")
  docker rm "$cid" >/dev/null
  bytes=$(docker image inspect -f '{{.Size}}' "$tag")
  model_bytes=$(docker run --rm "$tag" du -sb models | cut -f1)
else
  [ "$(id -u)" -eq 0 ] || die "the chroot smoke test needs root"
  root="$work/smoke-rootfs"
  cleanup() {
    [ -n "${pid:-}" ] && kill -KILL "$pid" 2>/dev/null || true
    umount "$root/proc" "$root/dev" 2>/dev/null || true
  }
  trap cleanup EXIT
  umount "$root/proc" "$root/dev" 2>/dev/null || true
  rm -rf "$root" && mkdir -p "$root"
  cid=$(podman create "$tag")
  podman export "$cid" | tar -C "$root" -x
  podman rm "$cid" >/dev/null
  mount -t proc proc "$root/proc"
  mount --bind /dev "$root/dev"
  cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
  server_config >"$root/opt/vte/smoke.pbtxt"
  # as the image's USER, from its WORKDIR
  in_image="chroot --userspec=10001:10001 $root /usr/bin/env HOME=/opt/vte"
  (cd / && exec chroot --userspec=10001:10001 "$root" /bin/sh -c \
    'cd /opt/vte && exec vte-server --config smoke.pbtxt') &
  pid=$!
  check_calls "$in_image"
  t0=$(date +%s.%N)
  kill -TERM "$pid"
  rc=0
  wait "$pid" || rc=$?
  pid=""
  bytes=$(podman image inspect -f '{{.Size}}' "$tag")
  model_bytes=$(du -sb "$root/opt/vte/models" | cut -f1)
fi
stop_s=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
[ "$rc" -eq 0 ] || die "vte-server exited with $rc after SIGTERM"
log "SIGTERM: exit 0 after ${stop_s} s"
served=$(models_served | paste -sd' ')
repo_bytes=$(cd "$here/models" && du -scb models.pbtxt $served | tail -1 | cut -f1)
echo "image $tag: $((bytes / 1000000)) MB; models/ in the image: $((model_bytes / 1000)) kB" \
  "(the served names $served in the repository: $((repo_bytes / 1000)) kB)"
