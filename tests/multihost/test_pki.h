#pragma once
// A throw-away PKI for the secure profile (deploy/dds/make_test_pki.sh) in a temporary folder,
// named by $UNTHROTTLE_DDS_PKI for this process and the processes it starts while it lives.

#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "tests/multihost/test_network.h"

namespace unthrottle::multihost {

class TestPki {
 public:
  TestPki()
      : folder_(std::filesystem::temp_directory_path() /
                ("multihost-pki-" + std::to_string(getpid()))) {
    if (Shell(std::string(MAKE_TEST_PKI) + " " + folder_.string() + " >/dev/null") != 0)
      throw std::runtime_error(std::string(MAKE_TEST_PKI) + " failed");
    setenv("UNTHROTTLE_DDS_PKI", folder_.c_str(), 1);
  }
  ~TestPki() {
    unsetenv("UNTHROTTLE_DDS_PKI");
    std::filesystem::remove_all(folder_);
  }
  TestPki(const TestPki&) = delete;
  TestPki& operator=(const TestPki&) = delete;

 private:
  std::filesystem::path folder_;
};

}  // namespace unthrottle::multihost
