// The payloads the roles only parse and print: Credit (actors), Control (every role),
// EpisodeSummary, EvalResult and Stats (launcher and monitor, which log them as JSON lines).
// The first byte picks the type, the rest is the payload, parsed like Subscriber<Msg> does.
// A payload that parses serialises back to bytes that parse to the same message, and prints
// as JSON that reads back as that type (what stats.jsonl and `unthrottle monitor` hold).

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/json_util.h>

#include "tests/fuzz/fuzz_target.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::fuzz {
namespace {

// Map entries in key order, so that equal messages give equal bytes.
std::string Deterministic(const google::protobuf::Message& message) {
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    message.SerializeToCodedStream(&coded);
  }
  return bytes;
}

template <class Msg>
Outcome Check(const uint8_t* data, size_t size) {
  Msg message;
  if (size > INT32_MAX || !message.ParseFromArray(data, static_cast<int>(size)))
    return Outcome::kRejected;
  const std::string bytes = Deterministic(message);
  Msg again;
  FUZZ_CHECK(again.ParseFromString(bytes), "a parsed message does not parse after serialising");
  FUZZ_CHECK(Deterministic(again) == bytes, "serialise-parse-serialise changes the message");

  google::protobuf::util::JsonPrintOptions print;
  print.preserve_proto_field_names = true;
  std::string json;
  const auto printed = google::protobuf::util::MessageToJsonString(message, &json, print);
  FUZZ_CHECK(printed.ok(), "cannot print as JSON: " + printed.ToString());
  Msg from_json;
  const auto read = google::protobuf::util::JsonStringToMessage(json, &from_json);
  FUZZ_CHECK(read.ok(), "its JSON does not read back: " + read.ToString() + ": " + json);
  return Outcome::kAccepted;
}

}  // namespace

Outcome FuzzMessages(const uint8_t* data, size_t size) {
  if (size == 0) return Outcome::kRejected;
  const uint8_t* payload = data + 1;
  const size_t length = size - 1;
  switch (data[0] % 5) {
    case 0:
      return Check<msg::Credit>(payload, length);
    case 1:
      return Check<msg::Control>(payload, length);
    case 2:
      return Check<msg::EpisodeSummary>(payload, length);
    case 3:
      return Check<msg::EvalResult>(payload, length);
    default:
      return Check<msg::Stats>(payload, length);
  }
}

}  // namespace unthrottle::fuzz
