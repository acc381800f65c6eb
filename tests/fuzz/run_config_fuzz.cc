// The run configuration as a user or a run folder hands it over: text format for
// ParseRunConfig (what LoadRunConfig and every role main read), or, when the input starts
// with a NUL byte, one "field.path=value" override per line for ApplyOverrides on top of a
// valid config (what `--set` does). Either ConfigError comes back, or a config that
// validates and survives FormatRunConfig -> ParseRunConfig unchanged.

#include <sstream>
#include <string>
#include <vector>

#include "common/run_config.h"
#include "tests/fuzz/fuzz_target.h"

namespace unthrottle::fuzz {
namespace {

void CheckUsable(const config::RunConfig& config) {
  try {
    ValidateRunConfig(config);
  } catch (const ConfigError& error) {
    Fail(std::string("an accepted config does not validate: ") + error.what());
  }
  const std::string formatted = FormatRunConfig(config);
  config::RunConfig reread;
  try {
    reread = ParseRunConfig(formatted, "<formatted>");
  } catch (const ConfigError& error) {
    Fail(std::string("a formatted config does not parse: ") + error.what() + "\n" + formatted);
  }
  FUZZ_CHECK(FormatRunConfig(reread) == formatted, "format -> parse -> format changes it");
}

}  // namespace

Outcome FuzzRunConfig(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  config::RunConfig config;
  try {
    if (!text.empty() && text[0] == '\0') {
      std::vector<std::string> overrides;
      std::istringstream lines(text.substr(1));
      for (std::string line; std::getline(lines, line);) overrides.push_back(line);
      config = ParseRunConfig("total_steps: 1000", "<base>");
      ApplyOverrides(overrides, config);
    } else {
      config = ParseRunConfig(text, "<fuzz>");
    }
  } catch (const ConfigError& error) {
    // what() ends at the first NUL of a quoted input; only NUL-free inputs show the whole.
    const bool whole = text.find('\0', 1) == std::string::npos;
    FUZZ_CHECK(!whole || std::string(error.what()).find(':') != std::string::npos,
               std::string("an error without a location or field: ") + error.what());
    return Outcome::kRejected;
  }
  CheckUsable(config);
  return Outcome::kAccepted;
}

}  // namespace unthrottle::fuzz
