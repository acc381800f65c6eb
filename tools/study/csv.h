#pragma once
// The CSV conventions of a study's files (curves, series, figure data): one header line
// naming the columns, comma-separated fields with blanks around a field ignored, blank lines
// skipped, numbers written in their shortest exact form and read back strictly.

#include <charconv>
#include <cmath>
#include <istream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

namespace unthrottle::study {

struct CsvRow {
  std::string where;                // "source:line", for errors about this row
  std::vector<std::string> fields;  // trimmed, as many as the header has columns
};

// The rows after the header. The header must name `columns` in that order; every row must
// have as many fields. Throws std::runtime_error "source:line: ..." otherwise, and
// "source: empty, expected the header '...'" for an input without a header.
std::vector<CsvRow> ParseCsv(std::istream& in, const std::string& source,
                             const std::vector<std::string>& columns);

// `columns` joined by commas: the header line without its newline.
std::string CsvHeader(const std::vector<std::string>& columns);

// A field as a number of type T: all of it must parse, and a floating-point value must be
// finite. Throws std::runtime_error "where: column 'column': not a number: '...'" (or
// "not finite").
template <class T>
T ParseCsvNumber(const std::string& text, const std::string& where, const std::string& column) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [ptr, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc() || ptr != end || text.empty())
    throw std::runtime_error(where + ": column '" + column + "': not a number: '" + text + "'");
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value))
      throw std::runtime_error(where + ": column '" + column + "': not finite: '" + text + "'");
  }
  return value;
}

// The shortest text that reads back as exactly `value`.
template <class T>
std::string ShortestNumber(T value) {
  char buffer[64];
  const auto [ptr, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, ptr);
}

// Throws std::invalid_argument when `text` is empty or holds a comma or line break (it would
// not read back as one field); `what` names it in the message.
void RequireCsvName(const std::string& text, const std::string& what);

}  // namespace unthrottle::study
