#include "fixtures.h"

#include "test_paths.h"
#include "umf/motion/importers.h"

namespace umf::test {

Motion humanml3d_fixture_W() {
  const auto path = shared_data_dir() / "humanml3d" / "000000_new_joints.npy";
  return import_humanml3d(path, std::nullopt).people.front();
}

}  // namespace umf::test
