#include "proto/wire/envelope_cdr.h"

#include <cstring>

namespace unthrottle::wire {
namespace {

// Encapsulation identifiers (second byte of the header; the first is 0).
constexpr uint8_t kCdrBigEndian = 0x00;
constexpr uint8_t kCdrLittleEndian = 0x01;
constexpr uint8_t kCdr2BigEndian = 0x06;
constexpr uint8_t kCdr2LittleEndian = 0x07;

class CdrReader {
 public:
  CdrReader(const uint8_t* data, size_t size, bool swap, size_t max_alignment)
      : data_(data), size_(size), swap_(swap), max_alignment_(max_alignment) {}

  bool U32(uint32_t* value) { return Primitive(value); }
  bool U64(uint64_t* value) { return Primitive(value); }
  // A CDR string: length including the terminating NUL, the characters, the NUL.
  bool String(std::string_view* value) {
    uint32_t length;
    if (!U32(&length) || length == 0 || length > size_ - position_) return false;
    if (data_[position_ + length - 1] != '\0') return false;
    *value = std::string_view(reinterpret_cast<const char*>(data_ + position_), length - 1);
    position_ += length;
    return true;
  }
  bool Octets(const uint8_t** begin, uint32_t* length) {
    if (!U32(length) || *length > size_ - position_) return false;
    *begin = data_ + position_;
    position_ += *length;
    return true;
  }

 private:
  template <class T>
  bool Primitive(T* value) {
    const size_t alignment = sizeof(T) < max_alignment_ ? sizeof(T) : max_alignment_;
    const size_t aligned = (position_ + alignment - 1) / alignment * alignment;
    if (aligned > size_ || sizeof(T) > size_ - aligned) return false;
    std::memcpy(value, data_ + aligned, sizeof(T));
    if (swap_) *value = Swap(*value);
    position_ = aligned + sizeof(T);
    return true;
  }
  static uint32_t Swap(uint32_t value) { return __builtin_bswap32(value); }
  static uint64_t Swap(uint64_t value) { return __builtin_bswap64(value); }

  const uint8_t* data_;
  size_t size_;
  bool swap_;
  size_t max_alignment_;
  size_t position_ = 0;
};

}  // namespace

std::optional<DecodedEnvelope> DecodeEnvelope(const uint8_t* data, size_t size) {
  if (size < 4 || data[0] != 0) return std::nullopt;
  const uint8_t encoding = data[1];
  bool big_endian;
  size_t max_alignment;
  switch (encoding) {
    case kCdrBigEndian:
    case kCdrLittleEndian:
      big_endian = encoding == kCdrBigEndian;
      max_alignment = 8;
      break;
    case kCdr2BigEndian:
    case kCdr2LittleEndian:
      big_endian = encoding == kCdr2BigEndian;
      max_alignment = 4;
      break;
    default:
      return std::nullopt;
  }
  const bool host_big_endian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
  // Alignment counts from the end of the encapsulation header.
  CdrReader reader(data + 4, size - 4, big_endian != host_big_endian, max_alignment);
  DecodedEnvelope envelope;
  if (!reader.String(&envelope.run_id) || !reader.String(&envelope.sender) ||
      !reader.U64(&envelope.sequence) || !reader.U32(&envelope.type) ||
      !reader.U32(&envelope.payload_size) ||
      !reader.Octets(&envelope.payload, &envelope.payload_length))
    return std::nullopt;
  return envelope;
}

}  // namespace unthrottle::wire
