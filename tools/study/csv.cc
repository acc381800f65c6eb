#include "tools/study/csv.h"

#include <sstream>

namespace unthrottle::study {
namespace {

std::string Trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

}  // namespace

std::string CsvHeader(const std::vector<std::string>& columns) {
  std::string header;
  for (size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
  return header;
}

std::vector<CsvRow> ParseCsv(std::istream& in, const std::string& source,
                             const std::vector<std::string>& columns) {
  std::vector<CsvRow> rows;
  std::string line;
  int line_number = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (Trim(line).empty()) continue;
    CsvRow row{source + ":" + std::to_string(line_number), SplitFields(line)};
    if (!header_seen) {
      if (row.fields != columns) {
        throw std::runtime_error(row.where + ": expected the header '" + CsvHeader(columns) +
                                 "', got '" + Trim(line) + "'");
      }
      header_seen = true;
      continue;
    }
    if (row.fields.size() != columns.size()) {
      throw std::runtime_error(row.where + ": expected " + std::to_string(columns.size()) +
                               " fields, got " + std::to_string(row.fields.size()));
    }
    rows.push_back(std::move(row));
  }
  if (!header_seen) {
    throw std::runtime_error(source + ": empty, expected the header '" + CsvHeader(columns) + "'");
  }
  return rows;
}

void RequireCsvName(const std::string& text, const std::string& what) {
  if (text.empty() || text.find_first_of(",\r\n") != std::string::npos)
    throw std::invalid_argument(what + " '" + text + "' is empty or holds a comma or line break");
}

}  // namespace unthrottle::study
