#pragma once
// Where a message's time goes between two roles, per topic, summed over every endpoint of this
// process: serialising it (Publisher), the write call (RawWriter: Cyclone's write path, local
// delivery into the readers' caches included), from the write to the reader's take (the
// reader's wake-up, and any time the message waited while its reader was busy elsewhere), and
// parsing it (Subscriber). `unthrottle bench e2e` reads them after an embedded run, whose roles
// all live in its process, to show what the pipeline adds to each lockstep step.
//
// Every endpoint holds its topic's counters from its construction; recording is a few relaxed
// atomic additions and clock reads (tens of nanoseconds per message).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>

namespace unthrottle::wire {

struct HopTimes {
  uint64_t written = 0;     // messages written
  uint64_t encode_ns = 0;   // serialising them
  uint64_t write_ns = 0;    // in the write call
  uint64_t taken = 0;       // messages taken (one written message may be taken by several)
  uint64_t transit_ns = 0;  // from the write's start (Cyclone's source timestamp) to the take
  uint64_t decode_ns = 0;   // parsing them
};

// One topic's counters; endpoints add to them from any thread.
class HopCounters {
 public:
  void AddWrite(std::chrono::nanoseconds encode, std::chrono::nanoseconds write);
  void AddTake(std::chrono::nanoseconds transit, std::chrono::nanoseconds decode);
  HopTimes Read() const;
  void Reset();

 private:
  std::atomic<uint64_t> written_{0}, encode_ns_{0}, write_ns_{0};
  std::atomic<uint64_t> taken_{0}, transit_ns_{0}, decode_ns_{0};
};

// The counters of the topic named `topic`, made on first use and kept for the process's life.
HopCounters& HopCountersOf(const std::string& topic);
// Every topic's sums since the process started or ResetHopTimes.
std::map<std::string, HopTimes> ReadHopTimes();
void ResetHopTimes();

}  // namespace unthrottle::wire
