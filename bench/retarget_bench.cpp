// `umf bench retarget`: inverse kinematics of the CMU 01_01 clip (one person, 30 fps) onto its
// humanoid on one core: retarget_motion (humanoid build and MuJoCo compile included) `repeats`
// times, median wall time; frames_per_s = frames / that time; the target is 5,000.
// The templates come from $UMF_MODELS_DIR/humanoid when set, else the source checkout's models/.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "umf/bench/bench.h"
#include "umf/motion/error.h"
#include "umf/motion/importers.h"
#include "umf/retarget/ik.h"

namespace umf::bench {
namespace {

std::filesystem::path humanoid_templates() {
  if (const char* dir = std::getenv("UMF_MODELS_DIR")) return std::filesystem::path(dir) / "humanoid";
  return std::filesystem::path(UMF_BENCH_MODELS_DIR) / "humanoid";
}

nlohmann::json bench_retarget(const BenchOptions& options, std::ostream& log) {
  const std::filesystem::path clip = options.data_dir.empty()
                                         ? std::filesystem::path("/usr/share/assimp/models/BVH/01_01.bvh")
                                         : std::filesystem::path(options.data_dir);
  if (!std::filesystem::exists(clip))
    fail(clip.string(), "benchmark input not found (install assimp-testmodels)");
  const Motion motion = import_bvh(clip, BvhImportOptions{}).people.at(0);
  const std::filesystem::path templates = humanoid_templates();
  std::vector<double> times;
  RetargetResult r;
  for (int i = 0; i < std::max(1, options.repeats); ++i) {
    const auto start = std::chrono::steady_clock::now();
    r = retarget_motion(motion, {}, templates, clip.string());
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(times.begin(), times.end());
  const double s = times[times.size() / 2];
  log << "retarget: " << r.num_frames << " frames in " << s * 1e3 << " ms (median of "
      << times.size() << "), mean error " << r.mean_error_m * 1e3 << " mm, max "
      << r.max_error_m * 1e3 << " mm, " << r.warnings.size() << " limit warning(s)\n";
  return {{"clip", clip.string()},
          {"frames", r.num_frames},
          {"seconds", s},
          {"frames_per_s", r.num_frames / s},
          {"target_frames_per_s", 5000},
          {"mean_error_mm", r.mean_error_m * 1e3},
          {"max_error_mm", r.max_error_m * 1e3},
          {"warnings", r.warnings.size()}};
}

}  // namespace

const Benchmark& retarget_benchmark() {
  static const Benchmark b{"retarget",
                           "inverse kinematics of the CMU clip onto its MuJoCo humanoid on one core "
                           "(frames/s, joint position error)",
                           bench_retarget};
  return b;
}

}  // namespace umf::bench
