#pragma once
#include <stdexcept>
#include <string>

namespace unthrottle::wire {

// A DDS call failed, or a publish could not complete within the topic's blocking time.
class WireError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace unthrottle::wire
