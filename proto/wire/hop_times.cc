#include "proto/wire/hop_times.h"

#include <memory>

#include "common/mutex.h"

namespace unthrottle::wire {
namespace {

uint64_t Ns(std::chrono::nanoseconds duration) {
  return duration.count() > 0 ? static_cast<uint64_t>(duration.count()) : 0;
}

struct Registry {
  Mutex mutex;
  std::map<std::string, std::unique_ptr<HopCounters>> topics UNTHROTTLE_GUARDED_BY(mutex);
};

Registry& TheRegistry() {
  static Registry* registry = new Registry;  // outlives every endpoint, static ones included
  return *registry;
}

}  // namespace

void HopCounters::AddWrite(std::chrono::nanoseconds encode, std::chrono::nanoseconds write) {
  written_.fetch_add(1, std::memory_order_relaxed);
  encode_ns_.fetch_add(Ns(encode), std::memory_order_relaxed);
  write_ns_.fetch_add(Ns(write), std::memory_order_relaxed);
}

void HopCounters::AddTake(std::chrono::nanoseconds transit, std::chrono::nanoseconds decode) {
  taken_.fetch_add(1, std::memory_order_relaxed);
  transit_ns_.fetch_add(Ns(transit), std::memory_order_relaxed);
  decode_ns_.fetch_add(Ns(decode), std::memory_order_relaxed);
}

HopTimes HopCounters::Read() const {
  HopTimes times;
  times.written = written_.load(std::memory_order_relaxed);
  times.encode_ns = encode_ns_.load(std::memory_order_relaxed);
  times.write_ns = write_ns_.load(std::memory_order_relaxed);
  times.taken = taken_.load(std::memory_order_relaxed);
  times.transit_ns = transit_ns_.load(std::memory_order_relaxed);
  times.decode_ns = decode_ns_.load(std::memory_order_relaxed);
  return times;
}

void HopCounters::Reset() {
  for (auto* counter : {&written_, &encode_ns_, &write_ns_, &taken_, &transit_ns_, &decode_ns_})
    counter->store(0, std::memory_order_relaxed);
}

HopCounters& HopCountersOf(const std::string& topic) {
  Registry& registry = TheRegistry();
  MutexLock lock(registry.mutex);
  auto& counters = registry.topics[topic];
  if (!counters) counters = std::make_unique<HopCounters>();
  return *counters;
}

std::map<std::string, HopTimes> ReadHopTimes() {
  Registry& registry = TheRegistry();
  MutexLock lock(registry.mutex);
  std::map<std::string, HopTimes> times;
  for (const auto& [topic, counters] : registry.topics) times[topic] = counters->Read();
  return times;
}

void ResetHopTimes() {
  Registry& registry = TheRegistry();
  MutexLock lock(registry.mutex);
  for (const auto& [topic, counters] : registry.topics) counters->Reset();
}

}  // namespace unthrottle::wire
