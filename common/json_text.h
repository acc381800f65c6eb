#pragma once
// JSON text for lines the project writes by hand around protobuf's JSON (stats.jsonl, the
// monitor's stream): names that come off the wire may hold anything, quotes included.

#include <string>

namespace unthrottle {

// `text` as a JSON string literal, quotes and escapes included.
std::string JsonQuoted(const std::string& text);

}  // namespace unthrottle
