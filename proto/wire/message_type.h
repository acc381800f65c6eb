#pragma once
#include <cstdint>
#include <string_view>

namespace unthrottle::wire {

// FNV-1a of the message's full protobuf name: stable across builds and languages.
constexpr uint32_t MessageTypeId(std::string_view full_name) {
  uint32_t hash = 2166136261u;
  for (char c : full_name) {
    hash ^= static_cast<uint8_t>(c);
    hash *= 16777619u;
  }
  return hash;
}

template <class Msg>
uint32_t MessageTypeIdOf() {
  static const uint32_t id = MessageTypeId(Msg::descriptor()->full_name());
  return id;
}

}  // namespace unthrottle::wire
