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

WaitSet::~WaitSet() {
  // Detaches every condition, an in-process reader's guard included (the reader keeps it).
  dds_delete(waitset_);
  // A condition whose reader is gone went with it; deleting it again fails harmlessly.
  for (dds_entity_t condition : conditions_) dds_delete(condition);
}

size_t WaitSet::AttachReader(const RawReader& reader) {
  const size_t index = attached_;
  if (reader.in_process()) {
    const dds_return_t attached =
        dds_waitset_attach(waitset_, reader.guard_condition(), static_cast<dds_attach_t>(index));
    if (attached < 0)
      throw WireError(std::string("waitset: cannot attach an in-process reader of ") +
                      reader.topic().name + ": " + dds_strretcode(attached));
    ++attached_;
    return index;
  }
  const dds_entity_t condition = dds_create_readcondition(reader.reader(), DDS_ANY_STATE);
  if (condition < 0)
    throw WireError(std::string("waitset: cannot watch a reader of ") + reader.topic().name + ": " +
                    dds_strretcode(condition));
  const dds_return_t attached =
      dds_waitset_attach(waitset_, condition, static_cast<dds_attach_t>(index));
  if (attached < 0) {
    dds_delete(condition);
    throw WireError(std::string("waitset: cannot attach a reader of ") + reader.topic().name +
                    ": " + dds_strretcode(attached));
  }
  conditions_.push_back(condition);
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
