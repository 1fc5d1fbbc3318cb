// Training logs (train_log.h).
#include "umf/generator/train_log.h"

#include <fstream>
#include <string>

#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf {

void append_log_line(const std::filesystem::path& path, const nlohmann::json& line) {
  std::ofstream out(path, std::ios::app);
  out << line.dump() << "\n";
  if (!out) fail(path.string(), "cannot write the training log");
}

void trim_log(const std::filesystem::path& path, int epochs) {
  if (!std::filesystem::exists(path)) return;
  std::ifstream in(path);
  std::string line, kept;
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded() && j.value("epoch", 0) <= epochs) kept += line + "\n";
  }
  write_file_atomic(path, kept);
}

}  // namespace umf
