#pragma once
// The wall clock's now as text (strftime `format`), in local time or UTC: for run ids, folder
// names and the records beside results.

#include <string>

namespace unthrottle {

std::string LocalTimeText(const char* format);
std::string UtcTimeText(const char* format);

}  // namespace unthrottle
