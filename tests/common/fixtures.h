// Real motion fixtures shared by the test suites.
#pragma once

#include "umf/motion/motion.h"

namespace umf::test {

// HumanML3D clip 000000 (116 frames, 20 fps) from ../shared/data, through the real importer:
// Y-up turned Z-up, nothing else. Call after UMF_REQUIRE_SHARED_DATA().
Motion humanml3d_fixture_W();

}  // namespace umf::test
