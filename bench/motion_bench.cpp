// Benchmarks of the motion core: BVH import, InterGen features, scene file I/O.
// Each times its work `repeats` times on the real CMU clip (assimp-testmodels) and reports the
// median wall time and a throughput.
#include <filesystem>
#include <unistd.h>

#include "umf/bench/bench.h"
#include "umf/motion/error.h"
#include "umf/motion/features.h"
#include "umf/motion/importers.h"
#include "umf/motion/scene_io.h"

namespace umf::bench {
namespace {

const std::filesystem::path kCmuClip = "/usr/share/assimp/models/BVH/01_01.bvh";

std::filesystem::path input_clip(const BenchOptions& options) {
  const std::filesystem::path clip = options.data_dir.empty() ? kCmuClip : std::filesystem::path(options.data_dir);
  if (!std::filesystem::exists(clip)) fail(clip.string(), "benchmark input not found (install assimp-testmodels)");
  return clip;
}

nlohmann::json bench_bvh_import(const BenchOptions& options, std::ostream& log) {
  const auto clip = input_clip(options);
  Scene scene;
  const double seconds = median_seconds(options.repeats, [&] { scene = import_bvh(clip, BvhImportOptions{}); });
  const double source_frames = scene.source["source_frames"].get<double>();
  log << "bvh_import: " << clip.string() << ", " << source_frames << " source frames -> "
      << scene.num_frames() << " frames in " << seconds * 1e3 << " ms (median of " << options.repeats << ")\n";
  return {{"input", clip.string()},
          {"seconds", seconds},
          {"source_frames_per_s", source_frames / seconds}};
}

nlohmann::json bench_features(const BenchOptions& options, std::ostream& log) {
  const Scene scene = import_bvh(input_clip(options), BvhImportOptions{});
  const Motion& motion = scene.people[0];
  const CanonicalFrame frame = canonical_frame(motion);
  FeatureMatrix features;
  const double forward_s = median_seconds(options.repeats, [&] { features = features_from_motion(motion, frame); });
  Motion back;
  const double inverse_s = median_seconds(options.repeats, [&] { back = motion_from_features(features, frame, motion.fps); });
  const double frames = static_cast<double>(motion.num_frames());
  log << "features: " << frames << " frames, to features " << forward_s * 1e3 << " ms, back "
      << inverse_s * 1e3 << " ms\n";
  return {{"frames", frames},
          {"features_frames_per_s", frames / forward_s},
          {"inverse_frames_per_s", frames / inverse_s}};
}

nlohmann::json bench_scene_io(const BenchOptions& options, std::ostream& log) {
  Scene scene = import_bvh(input_clip(options), BvhImportOptions{});
  // Eight people: the size of a group scene.
  scene.people = std::vector<Motion>(8, scene.people[0]);
  const auto path = std::filesystem::temp_directory_path() /
                    ("umf-bench-scene-" + std::to_string(::getpid()) + ".npz");
  const double write_s = median_seconds(options.repeats, [&] { scene_write(path, scene); });
  const double bytes = static_cast<double>(std::filesystem::file_size(path));
  Scene back;
  const double read_s = median_seconds(options.repeats, [&] { back = scene_read(path); });
  std::filesystem::remove(path);
  log << "scene_io: " << scene.num_people() << " people x " << scene.num_frames() << " frames, "
      << bytes / 1e6 << " MB, write " << write_s * 1e3 << " ms, read " << read_s * 1e3 << " ms\n";
  return {{"people", scene.num_people()},
          {"frames", scene.num_frames()},
          {"bytes", bytes},
          {"write_mb_per_s", bytes / 1e6 / write_s},
          {"read_mb_per_s", bytes / 1e6 / read_s}};
}

}  // namespace

const std::vector<Benchmark>& benchmarks() {
  static const std::vector<Benchmark> all = {
      {"bvh_import", "parse the CMU 01_01 clip and map it onto SMPL-22 at 30 fps", bench_bvh_import},
      {"features", "InterGen 262-dim features of the CMU clip and back", bench_features},
      {"scene_io", "write and read an 8-person scene of the CMU clip", bench_scene_io},
      engine_benchmark(),
      corpus_benchmark(),
      retarget_benchmark(),
      sim_benchmark(),
      bridge_benchmark(),
      vae_benchmark(),
      generate_benchmark(),
  };
  return all;
}

}  // namespace umf::bench
