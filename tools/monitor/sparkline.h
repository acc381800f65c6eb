#pragma once
// A series as a row of block characters (U+2581..U+2588), for the dashboard's episode returns
// and evaluation curve.

#include <cstddef>
#include <string>
#include <vector>

namespace unthrottle::monitor {

// The last `width` values, one UTF-8 block character each, scaled from the smallest (lowest
// block) to the largest (full block) of those shown; all equal: middle blocks. Non-finite
// values are spaces. Empty for no values.
std::string Sparkline(const std::vector<double>& values, size_t width);

}  // namespace unthrottle::monitor
