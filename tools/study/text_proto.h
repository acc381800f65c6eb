#pragma once
// A study folder's descriptions on disk: one protobuf message in text format per file.

#include <google/protobuf/message.h>

#include <filesystem>
#include <string>

namespace unthrottle::study {

// Parses the file into `message` (cleared first). Throws std::runtime_error
// "path: cannot open <what>" or "path:line:column: ..." for a file that does not parse.
void ReadTextProto(const std::filesystem::path& path, const std::string& what,
                   google::protobuf::Message* message);

// Text format, written atomically (text_file.h). Throws std::runtime_error when it cannot be
// written.
void WriteTextProto(const std::filesystem::path& path, const google::protobuf::Message& message);

}  // namespace unthrottle::study
