#include "tests/fuzz/mutator.h"

#include <cstring>
#include <limits>

namespace unthrottle::fuzz {
namespace {

// Values that sit on the edges parsers get wrong: sizes and signs of every width, then the
// float specials NaN, +inf, -inf, FLT_MAX and the double NaN.
const uint64_t kInteresting[] = {0,
                                 1,
                                 2,
                                 0x7f,
                                 0x80,
                                 0xff,
                                 0x7fff,
                                 0x8000,
                                 0xffff,
                                 0x7fffffff,
                                 0x80000000,
                                 0xffffffff,
                                 0x100000000ull,
                                 0x7fffffffffffffffull,
                                 0xffffffffffffffffull,
                                 0x7fc00000,
                                 0x7f800000,
                                 0xff800000,
                                 0x7f7fffff,
                                 0x7ff8000000000000ull};

constexpr size_t kMaxSize = 1 << 16;

}  // namespace

std::string Mutator::Mutate(const std::string& input, const std::vector<std::string>& others) {
  std::string bytes = input;
  const size_t count = 1 + Below(4);
  for (size_t i = 0; i < count; ++i) MutateOnce(bytes, others);
  if (bytes.size() > kMaxSize) bytes.resize(kMaxSize);
  return bytes;
}

void Mutator::MutateOnce(std::string& bytes, const std::vector<std::string>& others) {
  switch (Below(9)) {
    case 0:  // flip a bit
      if (!bytes.empty()) bytes[Below(bytes.size())] ^= static_cast<char>(1u << Below(8));
      break;
    case 1:  // a random byte
      if (!bytes.empty()) bytes[Below(bytes.size())] = static_cast<char>(rng_.NextU64());
      break;
    case 2: {  // an interesting value of 1, 2, 4 or 8 bytes, either byte order
      const uint64_t value = kInteresting[Below(sizeof(kInteresting) / sizeof(kInteresting[0]))];
      const size_t width = size_t{1} << Below(4);
      if (bytes.size() < width) break;
      const size_t at = Below(bytes.size() - width + 1);
      const bool big_endian = Below(2) == 1;
      for (size_t b = 0; b < width; ++b) {
        const size_t shift = 8 * (big_endian ? width - 1 - b : b);
        bytes[at + b] = static_cast<char>(value >> shift);
      }
      break;
    }
    case 3: {  // insert random bytes
      const size_t length = 1 + Below(16);
      std::string inserted(length, '\0');
      for (char& c : inserted) c = static_cast<char>(rng_.NextU64());
      bytes.insert(Below(bytes.size() + 1), inserted);
      break;
    }
    case 4: {  // erase a range
      if (bytes.empty()) break;
      const size_t at = Below(bytes.size());
      bytes.erase(at, 1 + Below(std::min<size_t>(bytes.size() - at, 32)));
      break;
    }
    case 5: {  // repeat a range
      if (bytes.empty()) break;
      const size_t at = Below(bytes.size());
      const size_t length = 1 + Below(std::min<size_t>(bytes.size() - at, 64));
      const std::string range = bytes.substr(at, length);
      bytes.insert(Below(bytes.size() + 1), range);
      break;
    }
    case 6:  // truncate
      bytes.resize(Below(bytes.size() + 1));
      break;
    case 7: {  // splice: a prefix of this one, a suffix of another
      if (others.empty()) break;
      const std::string& other = others[Below(others.size())];
      bytes = bytes.substr(0, Below(bytes.size() + 1)) + other.substr(Below(other.size() + 1));
      break;
    }
    default: {  // add or subtract a small number from a byte (lengths, counts, tags)
      if (bytes.empty()) break;
      const size_t at = Below(bytes.size());
      bytes[at] =
          static_cast<char>(static_cast<uint8_t>(bytes[at]) + 1 + Below(8) - (Below(2) ? 0 : 9));
      break;
    }
  }
}

}  // namespace unthrottle::fuzz
