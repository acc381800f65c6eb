#pragma once
// The monitor's machine-readable stream (--json): one JSON object per line, for jq and
// scripts.
//
//   {"run_id":"...","topic":"stats","sender":"actor/0","sequence":12,"message":{...}}
//   {"run_id":"...","event":"lost","sender":"actor/0","reason":"silent for 3.1 s"}
//
// "message" is protobuf's JSON mapping of the received message with the .proto field names
// (64-bit integers as strings, as that mapping writes them), so that JsonStringToMessage
// reads it back into the message type of its topic. Events ("lost", "back") are the monitor's
// own liveness verdicts; they never carry "topic".

#include <google/protobuf/message.h>

#include <cstdint>
#include <string>

#include "tools/monitor/run_state.h"

namespace unthrottle::monitor {

std::string MessageLine(const std::string& run_id, const std::string& topic,
                        const std::string& sender, uint64_t sequence,
                        const google::protobuf::Message& message);

std::string EventLine(const std::string& run_id, const LivenessEvent& event);

}  // namespace unthrottle::monitor
