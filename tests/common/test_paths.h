// Paths the tests need: shared real data, the source tree, the built CLI, scratch folders.
#pragma once

#include <filesystem>
#include <string>

namespace umf::test {

// ../shared/data (or $UMF_SHARED_DIR/data); empty when it is not there.
std::filesystem::path shared_data_dir();

// Skips the current test with a message when shared data is missing (use as a statement).
#define UMF_REQUIRE_SHARED_DATA()                                                   \
  do {                                                                              \
    if (::umf::test::shared_data_dir().empty())                                     \
      GTEST_SKIP() << "shared data folder not found (set UMF_SHARED_DIR)";          \
  } while (0)

std::filesystem::path source_dir();
std::filesystem::path cli_path();

// The bundled word-vector vocabulary in the source tree.
std::filesystem::path bundled_vocab_path();

// A fresh, empty folder for this test (removed at the start of the next run of the same test).
std::filesystem::path scratch_dir();

// The CMU clip shipped by Debian's assimp-testmodels.
inline const std::filesystem::path kCmuBvh = "/usr/share/assimp/models/BVH/01_01.bvh";

}  // namespace umf::test
