#include "cli_util.h"

#include <cstdio>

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

}  // namespace umf::cli
