#include "test_paths.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace umf::test {

std::filesystem::path shared_data_dir() {
  const char* env = std::getenv("UMF_SHARED_DIR");
  const std::filesystem::path base = env ? std::filesystem::path(env) : std::filesystem::path(UMF_SHARED_DIR);
  const auto data = base / "data";
  return std::filesystem::is_directory(data) ? data : std::filesystem::path();
}

std::filesystem::path source_dir() { return UMF_SOURCE_DIR; }
std::filesystem::path cli_path() { return UMF_CLI_PATH; }

std::filesystem::path bundled_vocab_path() {
  return source_dir() / "models" / "vocab" / "wink-sg100d-30k.vocab";
}

std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  const auto dir = std::filesystem::temp_directory_path() / "umf-tests" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace umf::test
