#include "python.h"

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>

namespace umf::test {

bool have_numpy() {
  static const bool ok = std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0;
  return ok;
}

int run_python(const std::filesystem::path& dir, const std::string& code,
               const std::vector<std::filesystem::path>& args) {
  const std::filesystem::path script = dir / "check.py";
  std::ofstream(script) << code;
  std::string command = "/usr/bin/python3 '" + script.string() + "'";
  for (const auto& a : args) command += " '" + a.string() + "'";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace umf::test
