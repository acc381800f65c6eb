#include "common/time_text.h"

#include <ctime>

namespace unthrottle {
namespace {

std::string Format(const std::tm& time, const char* format) {
  char text[64];
  std::strftime(text, sizeof(text), format, &time);
  return text;
}

}  // namespace

std::string LocalTimeText(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  return Format(local, format);
}

std::string UtcTimeText(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  return Format(utc, format);
}

}  // namespace unthrottle
