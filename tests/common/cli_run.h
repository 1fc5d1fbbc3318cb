// Running the built `umf` binary from tests.
#pragma once

#include <filesystem>
#include <string>

namespace umf::test {

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `[env] umf args` in a shell (args are shell words: quote text yourself), with stdout and
// stderr captured through files in dir.
RunResult run_umf(const std::string& args, const std::filesystem::path& dir,
                  const std::string& env = "");

// A whole file as bytes in a string ("" when it cannot be read).
std::string slurp(const std::filesystem::path& path);

// Runs a shell command (e.g. ffprobe) and returns its stdout.
std::string shell_output(const std::string& command);

}  // namespace umf::test
