// The envelope decoder (proto/wire/envelope_cdr.h) on arbitrary bytes, against Cyclone's own
// CDR validation of the same type as the oracle: whatever Cyclone accepts as an Envelope
// (and so would hand to a reader) must decode to the same fields, and whatever we decode
// Cyclone must accept. Every view the decoder returns lies inside the input, and every strict
// prefix of what it consumed is rejected (each field is required).

#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstring>
#include <string_view>
#include <vector>

#include "envelope.h"
#include "proto/wire/envelope_cdr.h"
#include "tests/fuzz/fuzz_target.h"

namespace unthrottle::fuzz {
namespace {

bool Inside(const void* begin, size_t length, const uint8_t* data, size_t size) {
  const auto* p = static_cast<const uint8_t*>(begin);
  return p >= data && length <= size && p - data <= static_cast<ptrdiff_t>(size - length);
}

// A C string as our decoder sees it: up to the first NUL (the rest cannot match a run id).
std::string_view UpToNul(std::string_view text) { return text.substr(0, text.find('\0')); }

// The fields Cyclone reads from the CDR body, or false when it refuses it. `encoding` is the
// encapsulation identifier (0, 1: XCDR1 big/little endian; 6, 7: XCDR2).
bool CycloneReads(const uint8_t* body, size_t size, uint8_t encoding,
                  unthrottle_wire_Envelope* sample) {
  if (size > UINT32_MAX) return false;
  const bool big_endian = encoding == 0 || encoding == 6;
  const uint32_t xcdr = encoding >= 6 ? CDR_ENC_VERSION_2 : CDR_ENC_VERSION_1;
  // Normalisation works in place on an aligned copy, as Cyclone does with received data.
  std::vector<uint64_t> aligned((size + 7) / 8 + 1, 0);
  char* copy = reinterpret_cast<char*>(aligned.data());
  std::memcpy(copy, body, size);
  uint32_t offset = 0;
  const bool host_big_endian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
  if (dds_stream_normalize_data(copy, &offset, static_cast<uint32_t>(size),
                                big_endian != host_big_endian, xcdr,
                                unthrottle_wire_Envelope_desc.m_ops) == nullptr)
    return false;
  dds_istream_t stream;
  dds_istream_init(&stream, offset, copy, xcdr);
  dds_stream_read(&stream, reinterpret_cast<char*>(sample), unthrottle_wire_Envelope_desc.m_ops);
  dds_istream_fini(&stream);
  return true;
}

}  // namespace

Outcome FuzzEnvelope(const uint8_t* data, size_t size) {
  const std::optional<wire::DecodedEnvelope> decoded = wire::DecodeEnvelope(data, size);

  if (size >= 4 && data[0] == 0 && (data[1] == 0 || data[1] == 1 || data[1] == 6 || data[1] == 7)) {
    unthrottle_wire_Envelope sample{};
    const bool cyclone = CycloneReads(data + 4, size - 4, data[1], &sample);
    if (cyclone) {
      FUZZ_CHECK(decoded.has_value(), "Cyclone accepts an envelope the decoder rejects");
      FUZZ_CHECK(UpToNul(decoded->run_id) == sample.run_id, "run_id differs from Cyclone's");
      FUZZ_CHECK(UpToNul(decoded->sender) == sample.sender, "sender differs from Cyclone's");
      FUZZ_CHECK(decoded->sequence == sample.sequence_number, "sequence differs from Cyclone's");
      FUZZ_CHECK(decoded->type == sample.type, "type differs from Cyclone's");
      FUZZ_CHECK(decoded->payload_size == sample.payload_size, "payload_size differs");
      FUZZ_CHECK(decoded->payload_length == sample.payload._length, "payload length differs");
      FUZZ_CHECK(
          sample.payload._length == 0 ||
              std::memcmp(decoded->payload, sample.payload._buffer, sample.payload._length) == 0,
          "payload bytes differ from Cyclone's");
      dds_stream_free_sample(&sample, unthrottle_wire_Envelope_desc.m_ops);
    } else {
      FUZZ_CHECK(!decoded.has_value(), "the decoder accepts an envelope Cyclone refuses");
    }
  }
  if (!decoded) return Outcome::kRejected;

  FUZZ_CHECK(Inside(decoded->run_id.data(), decoded->run_id.size(), data, size),
             "run_id outside the input");
  FUZZ_CHECK(Inside(decoded->sender.data(), decoded->sender.size(), data, size),
             "sender outside the input");
  FUZZ_CHECK(Inside(decoded->payload, decoded->payload_length, data, size),
             "payload outside the input");
  const size_t consumed = static_cast<size_t>(decoded->payload - data) + decoded->payload_length;
  for (size_t prefix : {consumed - 1, consumed / 2, size_t{4}, size_t{3}}) {
    if (prefix >= consumed) continue;
    FUZZ_CHECK(!wire::DecodeEnvelope(data, prefix).has_value(),
               "a prefix of " + std::to_string(prefix) + " of " + std::to_string(consumed) +
                   " consumed bytes decodes");
  }
  return Outcome::kAccepted;
}

}  // namespace unthrottle::fuzz
