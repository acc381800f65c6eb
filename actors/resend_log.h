#pragma once
// What an actor sent that a replay may lack: every transition batch after the replay's
// newest snapshot (Credit.actor_persisted). A replay restarted from that snapshot, or a run
// resumed from a cut, gets the missing batches again, in the order and grouping first sent,
// so nothing the replay once acknowledged is lost and the table grows as it did.
//
// Counts are this actor's transitions sent (own_sent), the unit of Credit.actor_inserted.
// Batches are kept serialised. Memory: about `max_bytes` for batches the replay has
// acknowledged (by credit); those it has not are never dropped, and credit bounds them.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "unthrottle/messages.pb.h"

namespace unthrottle::actors {

class ResendLog {
 public:
  explicit ResendLog(size_t max_bytes) : max_bytes_(max_bytes) {}

  // Records a batch just sent; `sent_after` counts this actor's transitions sent, the batch's
  // included.
  void Add(const msg::TransitionBatch& batch, uint64_t sent_after);
  // The replay holds the first `inserted` transitions of this actor, the first `persisted`
  // of them in its newest snapshot. Drops what no restarted replay can lack, then
  // acknowledged batches beyond the memory bound, oldest first.
  void Acknowledge(uint64_t inserted, uint64_t persisted);

  // The batches that bring a replay holding `have` of this actor's transitions up to all that
  // were sent, oldest first (empty when it holds all). nullopt when the log does not reach
  // back to `have` at a batch boundary (dropped, or `have` is more than was sent).
  std::optional<std::vector<msg::TransitionBatch>> After(uint64_t have) const;

  // The batches sent after the last acknowledged count, with their sent_after.
  std::vector<std::pair<uint64_t, msg::TransitionBatch>> Unacknowledged() const;

  // Forgets everything: the actor's count restarts at `sent`.
  void Reset(uint64_t sent);

  uint64_t sent() const { return sent_; }
  size_t bytes() const { return bytes_; }
  size_t batches() const { return entries_.size(); }

 private:
  struct Entry {
    uint64_t first;  // transitions sent before this batch
    uint64_t end;    // sent_after
    std::string bytes;
  };

  size_t max_bytes_;
  std::deque<Entry> entries_;
  size_t bytes_ = 0;
  uint64_t acknowledged_ = 0;
  uint64_t sent_ = 0;
};

}  // namespace unthrottle::actors
