#include "common/json_text.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

namespace unthrottle {

std::string JsonQuoted(const std::string& text) {
  // protobuf's printer escapes exactly as its parser (and every JSON reader) expects.
  google::protobuf::Value value;
  value.set_string_value(text);
  std::string json;
  google::protobuf::util::MessageToJsonString(value, &json);
  return json;
}

}  // namespace unthrottle
