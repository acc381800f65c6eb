#!/usr/bin/env bash
# Installs every Debian package unthrottle needs (only what is missing; apt-get update only
# then), configures and builds in Release. Idempotent and quiet when everything is present.
# The compiler is clang 14 unless CC/CXX say otherwise: Debian 12's GCC 12.2 miscompiles
# AVX-512 code on this project's machines, and the learner's Eigen backend is about twice as
# fast with it (CMakeLists.txt turns AVX-512 off under GCC < 13).
#
#   deploy/setup.sh [BUILD_DIR]     (default: build)
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-$here/build}

packages=(
  cmake g++ make pkg-config
  libeigen3-dev
  cyclonedds-dev cyclonedds-tools
  libprotobuf-dev protobuf-compiler
  libtorch-dev
  libopenblas0-pthread   # LibTorch calls the system libblas.so.3: netlib's is several times slower
  libgtest-dev
  libcli11-dev libspdlog-dev libfmt-dev libzstd-dev
  python3 python3-matplotlib python3-protobuf
  openssl iproute2 procps
  clang-14                      # the compiler (see above)
  libclang-rt-14-dev            # tools/fuzz/run_fuzzers.sh: libFuzzer with ASan and UBSan
)

missing=()
for package in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$package")
done
if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: missing packages: ${missing[*]}; run as root or install them" >&2
    exit 1
  fi
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  CC=${CC:-clang-14} CXX=${CXX:-clang++-14} cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build_dir" -j"$(nproc)"
