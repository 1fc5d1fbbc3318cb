#include "cli_util.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "umf/motion/error.h"
#include "umf/motion/scene_io.h"

namespace umf::cli {

void make_parent_dirs(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code error;
  std::filesystem::create_directories(parent, error);
  if (error)
    fail(path.string(), "cannot create folder " + parent.string() + ": " + error.message());
}

void write_scene_and_report(const std::filesystem::path& path, const Scene& scene) {
  make_parent_dirs(path);
  scene_write(path, scene);
  std::printf("wrote %s: %d person(s), %lld frames at %g fps\n", path.string().c_str(),
              scene.num_people(), static_cast<long long>(scene.num_frames()), scene.fps());
}

namespace {

// <folder>/<relative> of the checkout: $<env_var>/<relative> when set (and only there), then
// <umf binary's folder>/../<folder>/<relative>, then <source checkout>/<folder>/<relative>.
std::filesystem::path bundled_path(const char* folder, const char* env_var,
                                   const std::string& relative) {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv(env_var); env != nullptr && *env != '\0') {
    const fs::path p = fs::path(env) / relative;
    if (!fs::is_regular_file(p))
      fail(p.string(), std::string("not found (") + env_var + " is set)");
    return p;
  }
  std::vector<fs::path> candidates;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) candidates.push_back(exe.parent_path().parent_path() / folder / relative);
  const fs::path this_file(__FILE__);  // <checkout>/cli/cli_util.cpp
  if (this_file.is_absolute())
    candidates.push_back(this_file.parent_path().parent_path() / folder / relative);
  std::string tried;
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p)) return p;
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  fail(relative, std::string("bundled file not found (looked in ") + tried + "); set " + env_var);
}

}  // namespace

std::filesystem::path bundled_model_path(const std::string& relative) {
  return bundled_path("models", "UMF_MODELS_DIR", relative);
}

std::filesystem::path bundled_scene_path(const std::string& name) {
  return bundled_path("scenes", "UMF_SCENES_DIR", name);
}

std::filesystem::path vocab_path(const std::string& option) {
  return option.empty() ? bundled_model_path("vocab/wink-sg100d-30k.vocab")
                        : std::filesystem::path(option);
}

std::filesystem::path config_path(const std::string& config, const std::string& folder) {
  if (config.find('/') != std::string::npos || config.ends_with(".json")) return config;
  return bundled_model_path("configs/" + folder + config + ".json");
}

std::filesystem::path humanoid_templates() {
  return bundled_model_path("humanoid/humanoid.json").parent_path();
}

ProgressBar::ProgressBar(const char* unit, int lines, bool quiet)
    : unit_(unit), lines_(lines), quiet_(quiet), tty_(::isatty(2) == 1) {}

ProgressBar::~ProgressBar() {
  if (open_line_) std::fputc('\n', stderr);
}

void ProgressBar::update(int64_t done, int64_t total) {
  if (quiet_ || total <= 0) return;
  const auto now = std::chrono::steady_clock::now();
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const int percent = static_cast<int>(100 * done / total);
  if (tty_) {
    if (done != total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const int filled = static_cast<int>(30 * done / total);
    const double eta = done > 0 ? seconds * double(total - done) / double(done) : 0.0;
    std::fprintf(stderr, "\r[%.*s%*s] %3d%% %lld/%lld %s, %.0f s, %.0f s left ", filled,
                 "##############################", 30 - filled, "", percent,
                 static_cast<long long>(done), static_cast<long long>(total), unit_, seconds, eta);
    open_line_ = done != total;
    if (done == total) std::fputc('\n', stderr);
  } else if (percent * lines_ / 100 > last_line_ || done == total) {
    last_line_ = percent * lines_ / 100;
    std::fprintf(stderr, "%3d%% %lld/%lld %s, %.0f s\n", percent, static_cast<long long>(done),
                 static_cast<long long>(total), unit_, seconds);
  }
}

}  // namespace umf::cli
