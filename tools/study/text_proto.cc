#include "tools/study/text_proto.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "tools/study/text_file.h"

namespace unthrottle::study {
namespace {

class FirstError : public google::protobuf::io::ErrorCollector {
 public:
  // Lines and columns from the tokenizer are zero-based.
  void AddError(int line, int column, const std::string& message) override {
    if (!error_)
      error_ = std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
  const std::optional<std::string>& error() const { return error_; }

 private:
  std::optional<std::string> error_;
};

}  // namespace

void ReadTextProto(const std::filesystem::path& path, const std::string& what,
                   google::protobuf::Message* message) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open " + what);
  std::stringstream text;
  text << in.rdbuf();
  message->Clear();
  FirstError errors;
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text.str(), message))
    throw std::runtime_error(path.string() + ":" + errors.error().value_or("does not parse"));
}

void WriteTextProto(const std::filesystem::path& path, const google::protobuf::Message& message) {
  std::string text;
  google::protobuf::TextFormat::PrintToString(message, &text);
  WriteTextFile(path, text);
}

}  // namespace unthrottle::study
