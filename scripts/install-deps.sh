#!/usr/bin/env bash
# Installs every build and test dependency of vte from Debian bookworm.
# Idempotent: packages already present are skipped by apt-get.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libtorch-dev libopenblas0-pthread
  libgloo-dev  # the Gloo headers that torch.distributed's ProcessGroupGloo.hpp includes (vte/dist)
  libmujoco-dev libqhull-dev
  libgl-dev libglx-dev libopengl-dev  # FindOpenGL, from mujocoConfig.cmake's find_dependency(OpenGL)
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libssl-dev  # OpenSSL's libcrypto: the TLS file checks (vte/serving/tls_files.cc)
  libabsl-dev prometheus-cpp-dev
  libmicrohttpd-dev  # the /metrics endpoint (vte/serving/metrics_http_server.h)
  libgtest-dev libgmock-dev
  libhdf5-dev
  libhnswlib-dev  # header-only HNSW for the search index (vte/search)
  python3 python3-h5py python3-numpy python3-grpcio python3-grpc-tools
  python3-yaml prometheus  # the deploy tests (tests/deploy)
  python3-protobuf python3-setuptools python3-pip python3-venv  # the Python SDK (python/)
  python3-pytest openssl  # its tests (tests/python); openssl also makes the TLS tests' certificates
  curl
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
