// Real motion fixtures shared by the test suites.
#pragma once

#include <filesystem>

#include "umf/motion/motion.h"

namespace umf::test {

// HumanML3D clip 000000 (116 frames, 20 fps) from ../shared/data, through the real importer:
// Y-up turned Z-up, nothing else. Call after UMF_REQUIRE_SHARED_DATA().
Motion humanml3d_fixture_W();

// The CMU clip (kCmuBvh) cut to its first `frames` frames (120 Hz; a quarter of them once
// imported at 30 fps), written to dir/cut.bvh; returns that path.
std::filesystem::path cmu_bvh_cut(const std::filesystem::path& dir, int frames);

}  // namespace umf::test
