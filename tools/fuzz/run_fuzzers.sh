#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) with clang, ASan and UBSan, fuzzes each one for
# SECONDS seconds starting from its committed corpus, and prints the executions per target.
# The corpus folders in the source tree are only read: what libFuzzer adds goes to a scratch
# folder, crashes to <build>/fuzz-artifacts/. Exit status 1 when a target crashed.
#
#   tools/fuzz/run_fuzzers.sh [SECONDS] [TARGET...]    (default: 60 s, every target)
#
# Environment: UNTHROTTLE_FUZZ_BUILD (default build-fuzz-clang), UNTHROTTLE_FUZZ_JOBS (build
# jobs, default 2), UNTHROTTLE_FUZZ_KEEP (a folder to keep the grown corpora in),
# ASAN_OPTIONS (default quarantine_size_mb=16).
set -euo pipefail

here=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-60}
shift || true
build=${UNTHROTTLE_FUZZ_BUILD:-$here/build-fuzz-clang}
jobs=${UNTHROTTLE_FUZZ_JOBS:-2}
if (($#)); then
  targets=("$@")
else
  mapfile -t targets < <(find "$here/tests/fuzz/corpus" -mindepth 1 -maxdepth 1 -type d \
    -printf '%f\n' | sort)
fi

if ! command -v clang++-14 >/dev/null; then
  echo "run_fuzzers: clang++-14 not found (deploy/setup.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 2
fi
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  CC=clang-14 CXX=clang++-14 cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release \
    -DUNTHROTTLE_FUZZ=ON >/dev/null
fi
cmake --build "$build" -j"$jobs" --target "${targets[@]/#/fuzz_}" >/dev/null

# A smaller quarantine than ASan's 256 MB: the snapshot target allocates fresh zstd buffers
# for every file, and on a VM the page faults of a large quarantine cost 5x the executions.
export ASAN_OPTIONS=${ASAN_OPTIONS:-quarantine_size_mb=16}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$build/fuzz-artifacts"
failed=0
printf '%-18s %8s %12s %10s %8s  %s\n' target seconds executions "exec/s" corpus result
for target in "${targets[@]}"; do
  work="$scratch/$target"
  mkdir -p "$work"
  log="$build/fuzz-artifacts/$target.log"
  status=0
  "$build/bin/fuzz_$target" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 \
    -rss_limit_mb=2048 -artifact_prefix="$build/fuzz-artifacts/$target-" \
    "$work" "$here/tests/fuzz/corpus/$target" >"$log" 2>&1 || status=$?
  executions=$(awk '/stat::number_of_executed_units/ {print $2}' "$log")
  rate=$(awk '/stat::average_exec_per_sec/ {print $2}' "$log")
  corpus=$(find "$work" "$here/tests/fuzz/corpus/$target" -type f | wc -l)
  result=ok
  if ((status != 0)); then
    result="FAILED (status $status, see $log)"
    failed=1
  fi
  printf '%-18s %8s %12s %10s %8s  %s\n' "$target" "$seconds" "${executions:-?}" "${rate:-?}" \
    "$corpus" "$result"
  if [[ -n "${UNTHROTTLE_FUZZ_KEEP:-}" ]]; then
    mkdir -p "$UNTHROTTLE_FUZZ_KEEP/$target"
    cp -n "$work"/* "$UNTHROTTLE_FUZZ_KEEP/$target/" 2>/dev/null || true
  fi
done
exit "$failed"
