#include "fixtures.h"

#include <fstream>

#include "test_paths.h"
#include "umf/motion/importers.h"
#include "umf/motion/io.h"

namespace umf::test {

Motion humanml3d_fixture_W() {
  const auto path = shared_data_dir() / "humanml3d" / "000000_new_joints.npy";
  return import_humanml3d(path, std::nullopt).people.front();
}

std::filesystem::path cmu_bvh_cut(const std::filesystem::path& dir, int frames) {
  std::ifstream in(kCmuBvh);
  std::string text, line;
  while (std::getline(in, line) && line.rfind("MOTION", 0) != 0) text += line + "\n";
  std::getline(in, line);  // Frames: 2752
  std::getline(in, line);  // Frame Time: .0083333
  text += "MOTION\nFrames: " + std::to_string(frames) + "\n" + line + "\n";
  for (int i = 0; i < frames && std::getline(in, line); ++i) text += line + "\n";
  write_file_atomic(dir / "cut.bvh", text);
  return dir / "cut.bvh";
}

}  // namespace umf::test
