// Interop checks against the system's numpy (/usr/bin/python3 with python3-numpy, which
// scripts/setup installs). Tests skip with a message when it is missing.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace umf::test {

// True when /usr/bin/python3 can import numpy (checked once).
bool have_numpy();

// Writes `code` to dir/check.py and runs it with the given arguments; returns its exit status.
int run_python(const std::filesystem::path& dir, const std::string& code,
               const std::vector<std::filesystem::path>& args);

#define UMF_REQUIRE_NUMPY()                                                         \
  do {                                                                              \
    if (!::umf::test::have_numpy())                                                 \
      GTEST_SKIP() << "/usr/bin/python3 with numpy not found (scripts/setup installs it)"; \
  } while (0)

}  // namespace umf::test
