#include "cli_util.h"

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
  if (error) fail(path.string(), "cannot create folder " + parent.string() + ": " + error.message());
}

void write_scene_and_report(const std::filesystem::path& path, const Scene& scene) {
  make_parent_dirs(path);
  scene_write(path, scene);
  std::printf("wrote %s: %d person(s), %lld frames at %g fps\n", path.string().c_str(),
              scene.num_people(), static_cast<long long>(scene.num_frames()), scene.fps());
}

std::filesystem::path bundled_model_path(const std::string& relative) {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("UMF_MODELS_DIR"); env != nullptr && *env != '\0') {
    const fs::path p = fs::path(env) / relative;
    if (!fs::is_regular_file(p)) fail(p.string(), "not found (UMF_MODELS_DIR is set)");
    return p;
  }
  std::vector<fs::path> candidates;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) candidates.push_back(exe.parent_path().parent_path() / "models" / relative);
  const fs::path this_file(__FILE__);  // <checkout>/cli/cli_util.cpp
  if (this_file.is_absolute())
    candidates.push_back(this_file.parent_path().parent_path() / "models" / relative);
  std::string tried;
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p)) return p;
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  fail(relative, "bundled file not found (looked in " + tried + "); set UMF_MODELS_DIR");
}

std::filesystem::path bundled_scene_path(const std::string& name) {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("UMF_SCENES_DIR"); env != nullptr && *env != '\0') {
    const fs::path p = fs::path(env) / name;
    if (!fs::is_regular_file(p)) fail(p.string(), "not found (UMF_SCENES_DIR is set)");
    return p;
  }
  std::vector<fs::path> candidates;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) candidates.push_back(exe.parent_path().parent_path() / "scenes" / name);
  const fs::path this_file(__FILE__);  // <checkout>/cli/cli_util.cpp
  if (this_file.is_absolute())
    candidates.push_back(this_file.parent_path().parent_path() / "scenes" / name);
  std::string tried;
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p)) return p;
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  fail(name, "bundled scene file not found (looked in " + tried + "); set UMF_SCENES_DIR");
}

std::filesystem::path humanoid_templates() {
  return bundled_model_path("humanoid/humanoid.json").parent_path();
}

}  // namespace umf::cli
