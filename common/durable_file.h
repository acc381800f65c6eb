#pragma once
// Files that must never be seen half-written (resume state): written to a temporary name
// beside the target, flushed to disk, renamed over the target, and the folder flushed, so a
// reader finds the previous whole file or the new whole one, even after a crash.

#include <filesystem>
#include <string>

namespace unthrottle {

// Creates missing parent folders. Throws std::runtime_error naming the path on failure; the
// previous file at `path`, if any, is then untouched.
void WriteFileDurably(const std::filesystem::path& path, const std::string& data);

}  // namespace unthrottle
