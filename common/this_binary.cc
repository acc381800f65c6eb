#include "common/this_binary.h"

#include <stdexcept>
#include <system_error>

namespace unthrottle {

std::filesystem::path ThisBinary() {
  std::error_code error;
  std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error)
    throw std::runtime_error("cannot find this executable (/proc/self/exe): " + error.message());
  return self;
}

std::filesystem::path ThisBinaryDir() { return ThisBinary().parent_path(); }

}  // namespace unthrottle
