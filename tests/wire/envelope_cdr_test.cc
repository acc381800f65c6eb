#include "proto/wire/envelope_cdr.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace unthrottle::wire {
namespace {

// Writes CDR by hand: XCDR1 aligns 8-byte values to 8, XCDR2 to 4.
class CdrBuilder {
 public:
  CdrBuilder(uint8_t encoding, bool big_endian, size_t max_alignment)
      : big_endian_(big_endian), max_alignment_(max_alignment), bytes_{0, encoding, 0, 0} {}

  CdrBuilder& U32(uint32_t value) { return Primitive(value, 4); }
  CdrBuilder& U64(uint64_t value) { return Primitive(value, 8); }
  CdrBuilder& String(const std::string& value) {
    U32(static_cast<uint32_t>(value.size() + 1));
    bytes_.insert(bytes_.end(), value.begin(), value.end());
    bytes_.push_back(0);
    return *this;
  }
  CdrBuilder& Octets(const std::string& value) {
    U32(static_cast<uint32_t>(value.size()));
    bytes_.insert(bytes_.end(), value.begin(), value.end());
    return *this;
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  CdrBuilder& Primitive(uint64_t value, size_t size) {
    const size_t alignment = std::min(size, max_alignment_);
    while ((bytes_.size() - 4) % alignment != 0) bytes_.push_back(0);
    for (size_t i = 0; i < size; ++i) {
      const size_t shift = 8 * (big_endian_ ? size - 1 - i : i);
      bytes_.push_back(static_cast<uint8_t>(value >> shift));
    }
    return *this;
  }

  bool big_endian_;
  size_t max_alignment_;
  std::vector<uint8_t> bytes_;
};

std::vector<uint8_t> Envelope(uint8_t encoding, bool big_endian, size_t max_alignment) {
  return CdrBuilder(encoding, big_endian, max_alignment)
      .String("run-7")
      .String("actor/0")
      .U64(0x0102030405060708ull)
      .U32(0xdeadbeef)
      .U32(5)
      .Octets("hello")
      .bytes();
}

void ExpectFields(const std::optional<DecodedEnvelope>& envelope) {
  ASSERT_TRUE(envelope);
  EXPECT_EQ(envelope->run_id, "run-7");
  EXPECT_EQ(envelope->sender, "actor/0");
  EXPECT_EQ(envelope->sequence, 0x0102030405060708ull);
  EXPECT_EQ(envelope->type, 0xdeadbeefu);
  EXPECT_EQ(envelope->payload_size, 5u);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(envelope->payload), envelope->payload_length),
            "hello");
}

TEST(DecodeEnvelope, ReadsBothEncodingsInBothByteOrders) {
  for (const auto& [encoding, big_endian, alignment] :
       {std::tuple<uint8_t, bool, size_t>{0x01, false, 8},
        {0x00, true, 8},
        {0x07, false, 4},
        {0x06, true, 4}}) {
    SCOPED_TRACE(static_cast<int>(encoding));
    const std::vector<uint8_t> bytes = Envelope(encoding, big_endian, alignment);
    ExpectFields(DecodeEnvelope(bytes.data(), bytes.size()));
  }
}

TEST(DecodeEnvelope, RejectsEveryTruncation) {
  const std::vector<uint8_t> bytes = Envelope(0x01, false, 8);
  for (size_t size = 0; size < bytes.size(); ++size)
    EXPECT_FALSE(DecodeEnvelope(bytes.data(), size)) << "cut to " << size << " bytes";
}

TEST(DecodeEnvelope, RejectsOversizedLengthsUnterminatedStringsAndOtherEncodings) {
  std::vector<uint8_t> bytes = Envelope(0x01, false, 8);
  std::vector<uint8_t> long_string = bytes;
  long_string[4] = 0xff;  // run_id's length, far past the end
  EXPECT_FALSE(DecodeEnvelope(long_string.data(), long_string.size()));
  std::vector<uint8_t> unterminated = bytes;
  unterminated[4 + 4 + 5] = 'x';  // run_id's NUL
  EXPECT_FALSE(DecodeEnvelope(unterminated.data(), unterminated.size()));
  std::vector<uint8_t> parameter_list = bytes;
  parameter_list[1] = 0x03;  // PL_CDR_LE
  EXPECT_FALSE(DecodeEnvelope(parameter_list.data(), parameter_list.size()));
}

}  // namespace
}  // namespace unthrottle::wire
