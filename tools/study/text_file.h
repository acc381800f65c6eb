#pragma once
// Whole-file writes that never leave a partial file behind: the text goes to a temporary
// file beside the target, which is renamed into place once complete.

#include <filesystem>
#include <string>

namespace unthrottle::study {

// Throws std::runtime_error naming the path when it cannot be written.
void WriteTextFile(const std::filesystem::path& path, const std::string& text);

}  // namespace unthrottle::study
