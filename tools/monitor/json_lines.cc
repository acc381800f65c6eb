#include "tools/monitor/json_lines.h"

#include <google/protobuf/util/json_util.h>

#include "common/json_text.h"

namespace unthrottle::monitor {

std::string MessageLine(const std::string& run_id, const std::string& topic,
                        const std::string& sender, uint64_t sequence,
                        const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  std::string body;
  if (!google::protobuf::util::MessageToJsonString(message, &body, options).ok()) body = "null";
  return "{\"run_id\":" + JsonQuoted(run_id) + ",\"topic\":" + JsonQuoted(topic) +
         ",\"sender\":" + JsonQuoted(sender) + ",\"sequence\":" + std::to_string(sequence) +
         ",\"message\":" + body + "}";
}

std::string EventLine(const std::string& run_id, const LivenessEvent& event) {
  return "{\"run_id\":" + JsonQuoted(run_id) + ",\"event\":\"" + (event.lost ? "lost" : "back") +
         "\",\"sender\":" + JsonQuoted(event.sender) + ",\"reason\":" + JsonQuoted(event.reason) +
         "}";
}

}  // namespace unthrottle::monitor
