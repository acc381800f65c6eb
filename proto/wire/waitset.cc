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
  dds_delete(waitset_);
  // A condition whose reader is gone went with it; deleting it again fails harmlessly.
  for (dds_entity_t condition : conditions_) dds_delete(condition);
}

size_t WaitSet::AttachReader(dds_entity_t reader) {
  const dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
  if (condition < 0)
    throw WireError(std::string("waitset: cannot watch a reader: ") + dds_strretcode(condition));
  const size_t index = conditions_.size();
  const dds_return_t attached =
      dds_waitset_attach(waitset_, condition, static_cast<dds_attach_t>(index));
  if (attached < 0) {
    dds_delete(condition);
    throw WireError(std::string("waitset: cannot attach a reader: ") + dds_strretcode(attached));
  }
  conditions_.push_back(condition);
  return index;
}

std::vector<size_t> WaitSet::Wait(std::chrono::nanoseconds timeout) {
  std::vector<dds_attach_t> triggered(conditions_.size());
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
