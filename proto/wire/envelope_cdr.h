#pragma once
// Reading an envelope straight from its serialised form, as DDS hands it over (dds_takecdr):
// no copy of the payload into a sample, and every length checked against the bytes there.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace unthrottle::wire {

// The fields of proto/envelope.idl, pointing into the bytes they were decoded from.
struct DecodedEnvelope {
  std::string_view run_id;
  std::string_view sender;
  uint64_t sequence = 0;
  uint32_t type = 0;
  uint32_t payload_size = 0;  // as declared by the sender
  const uint8_t* payload = nullptr;
  uint32_t payload_length = 0;  // as present
};

// Decodes the CDR of an Envelope: the 4-byte encapsulation header, then XCDR1 or XCDR2
// (plain, the type is final) in either byte order. nullopt if the bytes end early, a string
// lacks its terminator or the encapsulation is another one.
std::optional<DecodedEnvelope> DecodeEnvelope(const uint8_t* data, size_t size);

}  // namespace unthrottle::wire
