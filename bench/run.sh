#!/usr/bin/env bash
# Builds and runs the benchmarks, printing each one's figures.
#
#   bench/run.sh              # every benchmark
#   bench/run.sh --only NAME  # one benchmark (see --list)
#   BUILD_DIR=build-rel JOBS=1 bench/run.sh
#
# BUILD_DIR (default: build, relative to the repository root) is configured
# with the project's default flags if it has no CMakeCache.txt yet. JOBS is
# the build parallelism (default: nproc).
#
# sac_bench and iq_learn_bench set the same update in plain PyTorch beside
# ours (bench/off_policy_pytorch_peer.py); it needs Debian's python3-torch
# (`apt-get install python3-torch`), without which the column says
# "unavailable".
#
# To add a benchmark, add one `run_bench <target> [args...]` line to main().
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
[[ "${BUILD_DIR}" == /* ]] || BUILD_DIR="${ROOT}/${BUILD_DIR}"
JOBS="${JOBS:-$(nproc)}"

ONLY=""
LIST=0
MATCHED=0
NAMES=()

usage() { sed -n '2,17s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; }

# run_bench TARGET [ARGS...]: builds the CMake target TARGET (an executable in
# bench/) and runs it with ARGS, unless --only names another benchmark.
run_bench() {
  local name="$1"
  shift
  NAMES+=("${name}")
  if ((LIST)); then
    echo "${name}"
    return 0
  fi
  if [[ -n "${ONLY}" && "${ONLY}" != "${name}" ]]; then
    return 0
  fi
  MATCHED=$((MATCHED + 1))
  cmake --build "${BUILD_DIR}" --target "${name}" --parallel "${JOBS}" >&2
  echo "## ${name}"
  echo
  echo "\$ ${name} $*"
  echo
  "${BUILD_DIR}/bench/${name}" "$@"
  echo
}

main() {
  while (($#)); do
    case "$1" in
      --only)
        [[ $# -ge 2 ]] || { echo "run.sh: --only needs a NAME" >&2; exit 2; }
        ONLY="$2"
        shift 2
        ;;
      --only=*)
        ONLY="${1#--only=}"
        shift
        ;;
      --list)
        LIST=1
        shift
        ;;
      -h | --help)
        usage
        exit 0
        ;;
      *)
        echo "run.sh: unknown argument '$1' (try --help)" >&2
        exit 2
        ;;
    esac
  done

  if ((!LIST)) && [[ ! -f "${BUILD_DIR}/CMakeCache.txt" ]]; then
    cmake -S "${ROOT}" -B "${BUILD_DIR}" -G Ninja >&2
  fi

  # --- the benchmarks, one line each -----------------------------------------
  run_bench env_bench --steps=20000 --reps=5 --seed=1
  run_bench sac_bench
  run_bench sac_bench --default_malloc --no_peer
  run_bench math_bench --n=930 --dim=10 --reps=3 --seed=1
  run_bench iq_learn_bench
  run_bench ddp_bench --config="${ROOT}/configs/pipeline_hopper.pbtxt" --steps=40 --repeats=5
  run_bench ddp_bench --stage=sac --config="${ROOT}/configs/sac_hopper.pbtxt" --repeats=3
  run_bench ddp_bench --stage=sac --config="${ROOT}/configs/sac_hopper.pbtxt" --repeats=3 --batch=1024
  run_bench embed_bench --names=hopper,walker2d,halfcheetah --steps=1000 --batch=64

  # (the shipped bundle if models/ has one, else an untrained one of the
  # HalfCheetah pipeline's real sizes; data/halfcheetah.h5 if present)
  run_bench serving_bench --duration=5 --embed_duration=10 --rounds=2 \
    --concurrency=1,8,64 --seed=1 \
    --untrained_config=configs/pipeline_halfcheetah.pbtxt

  # exact against HNSW at the datasets' sizes and a synthetic 1e6 index
  # (add --index=<bundle>/search_index.bin for a real bundle's embeddings)
  run_bench search_bench --sizes=930,1000,10000,100000,1000000 \
    --queries=1000 --k=10 --m=16 --ef_construction=200 --ef_search=16,64,256 \
    --seed=1
  # StreamEmbed updates and steps-to-correct-level: needs a trained bundle
  # and its dataset (skipped without them)
  if [[ -d "${ROOT}/models/hopper" && -f "${ROOT}/data/hopper.h5" ]]; then
    local hopper
    hopper="$(ls -d "${ROOT}"/models/hopper/[0-9]* | sort -V | tail -1)"
    run_bench stream_bench --bundle="${hopper}" --dataset="${ROOT}/data/hopper.h5" \
      --reps=5 --grid=8 --svg="${BUILD_DIR}/stream_hopper.svg"
  fi
  # ---------------------------------------------------------------------------

  if ((!LIST)) && [[ -n "${ONLY}" && ${MATCHED} -eq 0 ]]; then
    echo "run.sh: no benchmark named '${ONLY}'; known: ${NAMES[*]}" >&2
    exit 2
  fi
}

main "$@"
