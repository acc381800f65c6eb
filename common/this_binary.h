#pragma once
// Where the running executable is: the build puts every binary of the project (role
// executables, the CLI, benchmarks, tests) and the LibTorch backend module in one folder, so
// each finds the others beside itself.

#include <filesystem>

namespace unthrottle {

// The running executable's path (/proc/self/exe, symlinks resolved). Throws
// std::runtime_error naming /proc/self/exe when it cannot be read (no /proc).
std::filesystem::path ThisBinary();

// The folder of ThisBinary(). Throws as it does.
std::filesystem::path ThisBinaryDir();

}  // namespace unthrottle
