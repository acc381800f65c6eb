// The libFuzzer driver of one target (UNTHROTTLE_FUZZ=ON builds one executable per target,
// fuzz_<name>, with FUZZ_TARGET_NAME set to its name). Run it on a copy of its corpus:
//   build-fuzz-clang/bin/fuzz_envelope -max_total_time=60 WORK_DIR tests/fuzz/corpus/envelope
// (tools/fuzz/run_fuzzers.sh does that for every target).

#include <cstdio>
#include <cstdlib>

#include "tests/fuzz/fuzz_target.h"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  unthrottle::fuzz::QuietLibraries();
  if (unthrottle::fuzz::FindTarget(FUZZ_TARGET_NAME) == nullptr) {
    std::fprintf(stderr, "no fuzz target %s\n", FUZZ_TARGET_NAME);
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const unthrottle::fuzz::Target* target = unthrottle::fuzz::FindTarget(FUZZ_TARGET_NAME);
  target->entry(data, size);
  return 0;
}
