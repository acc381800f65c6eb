#pragma once
// Waiting on several subscribers at once: a role that serves more than one topic blocks here
// instead of polling each in turn.

#include <dds/dds.h>

#include <chrono>
#include <cstddef>
#include <vector>

#include "proto/wire/participant.h"
#include "proto/wire/raw_endpoint.h"

namespace unthrottle::wire {

class WaitSet {
 public:
  // Throws WireError if DDS refuses the waitset.
  explicit WaitSet(Participant& participant);
  ~WaitSet();
  WaitSet(const WaitSet&) = delete;
  WaitSet& operator=(const WaitSet&) = delete;

  // Watches a subscriber (anything with raw(), a RawReader), on DDS or in-process, through
  // the reader's own condition (RawReader::condition); destroying the reader detaches it.
  // Returns its index among those attached: 0, 1, ...
  template <class Subscriber>
  size_t Attach(const Subscriber& subscriber) {
    return AttachReader(subscriber.raw());
  }
  size_t AttachReader(const RawReader& reader);

  // Blocks until at least one attached subscriber holds samples (valid or not: Poll may
  // still find nothing valid) or `timeout` passes. Returns the indices of those holding
  // samples, in attach order; empty on timeout.
  std::vector<size_t> Wait(std::chrono::nanoseconds timeout);

 private:
  dds_entity_t waitset_ = 0;
  size_t attached_ = 0;
};

}  // namespace unthrottle::wire
