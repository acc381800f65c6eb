#pragma once
// The fuzz targets: one entry point per parser of outside input (what arrives on the wire, the
// run config, a replay snapshot on disk), each feeding the bytes to the real code the roles
// run and checking what that code promises. Two drivers call them: libFuzzer
// (libfuzzer_main.cc, clang only, UNTHROTTLE_FUZZ=ON) and the corpus replay test
// (corpus_replay_test.cc, every build), over tests/fuzz/corpus/<name>/ and mutations of it.
//
// A broken promise (bad input accepted, stored data changed by a rejected message, an
// exception of an undocumented type) calls the failure handler: by default it prints the
// reason and aborts, which libFuzzer reports as a crash with the input saved.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace unthrottle::fuzz {

// What the code under test made of an input, so that the corpus replay can tell that the
// seeds still reach the accepting path after a format change.
enum class Outcome { kAccepted, kRejected };

using Entry = Outcome (*)(const uint8_t* data, size_t size);

struct Target {
  const char* name;  // the corpus folder: tests/fuzz/corpus/<name>/
  Entry entry;
};

// Every target, in a fixed order.
const std::vector<Target>& Targets();

// The target called `name`; nullptr if there is none.
const Target* FindTarget(const std::string& name);

// Silences the libraries' own logging (protobuf reports every string field that is not
// UTF-8), which would otherwise dominate a fuzzing run's time and output. Call once.
void QuietLibraries();

// Called with a description when a target's check fails; must not return normally (abort or
// throw). The default prints to stderr and aborts.
using FailureHandler = std::function<void(const std::string& what)>;
void SetFailureHandler(FailureHandler handler);
[[noreturn]] void Fail(const std::string& what);

// Entry points (one file each).
Outcome FuzzEnvelope(const uint8_t* data, size_t size);
Outcome FuzzTransitionBatch(const uint8_t* data, size_t size);
Outcome FuzzSampleRequests(const uint8_t* data, size_t size);
Outcome FuzzSampleBatch(const uint8_t* data, size_t size);
Outcome FuzzPolicyWeights(const uint8_t* data, size_t size);
Outcome FuzzEvalSnapshot(const uint8_t* data, size_t size);
Outcome FuzzMessages(const uint8_t* data, size_t size);
Outcome FuzzRunConfig(const uint8_t* data, size_t size);
Outcome FuzzReplaySnapshot(const uint8_t* data, size_t size);

}  // namespace unthrottle::fuzz

// Fails the target with the condition's text and location unless `condition` holds.
#define FUZZ_CHECK(condition, what)                                                     \
  do {                                                                                  \
    if (!(condition))                                                                   \
      ::unthrottle::fuzz::Fail(std::string(__FILE__) + ":" + std::to_string(__LINE__) + \
                               ": " #condition ": " + (what));                          \
  } while (false)
