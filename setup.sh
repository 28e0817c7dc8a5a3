#!/usr/bin/env bash
# setup.sh — the one set-up step of teflow: installs the Debian 12 packages it needs (idempotent;
# only missing ones, as root or through sudo), configures and builds with CMake + Ninja.
#
#   ./setup.sh                                   set up and build
#   ./setup.sh --test                            ... then run the whole test suite (ctest)
#   ./setup.sh --run experiments/X.yaml [ARGS]   set up, build only the programs and plugins, then
#                                                run an experiment with teflow-run
#
# Environment: BUILD_DIR (default: build), JOBS (default: 2), BUILD_TYPE (default: Release),
# TEFLOW_SETUP_SKIP_APT=1 to skip the package step (e.g. without root, packages already there).
set -euo pipefail
cd "$(dirname "$0")"

BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-2}
BUILD_TYPE=${BUILD_TYPE:-Release}

PACKAGES=(
  cmake ninja-build g++ pkg-config
  libtorch-dev            # LibTorch 1.13 (CPU)
  libopenblas0-pthread    # fast BLAS for LibTorch (about 4x ATLAS on a float GEMM)
  libyaml-cpp-dev libboost-dev libboost-filesystem-dev libcli11-dev
  libeigen3-dev libflann-dev liblz4-dev libceres-dev libhdf5-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgloo-dev             # the Gloo headers c10d needs (data-parallel training; not pulled in by libtorch-dev)
  clang-format            # the formatting check of the test suite (tests/check_format.sh)
  chromium                # the viewer's browser test (viewer/test/browser_test.mjs), headless
)
# Node.js (>= 20, which playwright-core needs; this machine kind has it) and npm install the viewer's
# three.js and playwright-core (viewer/package-lock.json); a machine without npm gets Debian's.
command -v npm >/dev/null || PACKAGES+=(nodejs npm)

step() { printf '\n==> %s\n' "$*"; }

install_packages() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "all ${#PACKAGES[@]} Debian packages are installed"
    return
  fi
  echo "installing: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "error: root or sudo is needed to install: ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

report_blas() {
  local blas
  blas=$(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3 2>/dev/null || true)
  case "$blas" in
    *openblas*) echo "BLAS used by LibTorch: OpenBLAS ($blas)" ;;
    *) echo "warning: the system BLAS is $blas, not OpenBLAS; LibTorch will be slower." \
            "Select it with: update-alternatives --config libblas.so.3-x86_64-linux-gnu" >&2 ;;
  esac
}

mode=build
if [ $# -gt 0 ]; then
  case "$1" in
    --test) mode=test; shift ;;
    --run) mode=run; shift; [ $# -ge 1 ] || { echo "usage: ./setup.sh --run EXPERIMENT.yaml [teflow-run args]" >&2; exit 2; } ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "unknown argument '$1'; use --test, --run EXPERIMENT.yaml or nothing" >&2; exit 2 ;;
  esac
fi

start=$(date +%s)
if [ "${TEFLOW_SETUP_SKIP_APT:-0}" != 1 ]; then
  step "Debian packages"
  install_packages
fi
report_blas

step "viewer: three.js and playwright-core (npm ci in viewer/)"
if [ -d viewer/node_modules/three ] && [ viewer/node_modules/.package-lock.json -nt viewer/package-lock.json ]; then
  echo "viewer/node_modules is up to date"
else
  (cd viewer && npm ci --no-audit --no-fund --loglevel=error)
fi

step "configure ($BUILD_DIR, $BUILD_TYPE)"
mkdir -p "$BUILD_DIR"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" -DTEFLOW_BUILD_TESTS=ON > "$BUILD_DIR/configure.log" 2>&1 \
  || { cat "$BUILD_DIR/configure.log"; exit 1; }
if [ "$mode" = run ]; then
  # The run needs the two programs and the plugins; tests and benchmarks wait for --test or a
  # plain ./setup.sh.
  step "build the programs and plugins (-j$JOBS)"
  cmake --build "$BUILD_DIR" -j "$JOBS" --target teflow_programs
else
  step "build (-j$JOBS)"
  cmake --build "$BUILD_DIR" -j "$JOBS"
fi
echo "set-up and build took $(( $(date +%s) - start )) s"

case "$mode" in
  test)
    step "tests"
    cd "$BUILD_DIR"
    exec ctest --output-on-failure -j "$JOBS"
    ;;
  run)
    step "teflow-run $*"
    exec "$BUILD_DIR/bin/teflow-run" "$@"
    ;;
esac
