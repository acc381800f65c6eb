#include "proto/wire/waitset.h"

#include <algorithm>
#include <string>

#include "proto/wire/error.h"

namespace unthrottle::wire {

WaitSet::WaitSet(Participant& participant) {
  waitset_ = dds_create_waitset(participant.handle());
  if (waitset_ < 0)
    throw WireError(std::string("cannot create a waitset: ") + dds_strretcode(waitset_));
}

// Detaches every condition; each belongs to its reader.
WaitSet::~WaitSet() { dds_delete(waitset_); }

size_t WaitSet::AttachReader(const RawReader& reader) {
  const size_t index = attached_;
  const dds_return_t attached =
      dds_waitset_attach(waitset_, reader.condition(), static_cast<dds_attach_t>(index));
  if (attached < 0)
    throw WireError(std::string("waitset: cannot attach a reader of ") + reader.topic().name +
                    ": " + dds_strretcode(attached));
  ++attached_;
  return index;
}

std::vector<size_t> WaitSet::Wait(std::chrono::nanoseconds timeout) {
  std::vector<dds_attach_t> triggered(attached_);
  const dds_return_t count = dds_waitset_wait(waitset_, triggered.data(), triggered.size(),
                                              std::max<int64_t>(timeout.count(), 0));
  if (count < 0) throw WireError(std::string("waitset: ") + dds_strretcode(count));
  std::vector<size_t> ready;
  for (dds_return_t i = 0; i < count && i < static_cast<dds_return_t>(triggered.size()); ++i)
    ready.push_back(static_cast<size_t>(triggered[i]));
  std::sort(ready.begin(), ready.end());
  return ready;
}

}  // namespace unthrottle::wire
