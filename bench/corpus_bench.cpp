// `umf bench corpus`: how fast `umf corpus build` makes clips, and the time 20,000 clips take.
//
// In one run: the generation of 200 clips on one thread (no writing: the generator alone), then
// a whole build of 400 clips (people 1-6, every thread: generation, scene files, captions and
// splits) into a temporary folder, removed afterwards. The target is 20,000 clips in
// under 10 minutes on 2 cores; projected_20000_s extrapolates the build rate.
#include <chrono>
#include <filesystem>
#include <thread>

#include "umf/bench/bench.h"
#include "umf/generator/corpus/build.h"

namespace umf::bench {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

nlohmann::json bench_corpus(const BenchOptions& options, std::ostream& log) {
  constexpr int kGenerated = 200, kBuilt = 400;
  auto start = Clock::now();
  int64_t frames = 0;
  for (int i = 0; i < kGenerated; ++i) {
    const corpus::GeneratedClip clip = corpus::corpus_generate_clip(1, i);
    frames += clip.scene.num_people() * clip.scene.people.front().num_frames();
  }
  const double generate_s = seconds_since(start);
  log << "corpus: generated " << kGenerated << " clips (" << frames << " person-frames) on one "
      << "thread in " << generate_s << " s\n";

  const fs::path out = fs::temp_directory_path() /
                       ("umf-bench-corpus-" + std::to_string(Clock::now().time_since_epoch().count()));
  corpus::CorpusBuildOptions build;
  build.out = out;
  build.clips = kBuilt;
  build.seed = 1;
  build.threads = options.threads;
  start = Clock::now();
  const corpus::CorpusBuildReport report = corpus::corpus_build(build);
  const double build_s = seconds_since(start);
  uintmax_t bytes = 0;
  for (const auto& entry : fs::recursive_directory_iterator(out))
    if (entry.is_regular_file()) bytes += entry.file_size();
  fs::remove_all(out);
  const int threads = options.threads > 0 ? options.threads
                                          : static_cast<int>(std::thread::hardware_concurrency());
  log << "corpus: built " << kBuilt << " clips with " << threads << " thread(s) in " << build_s
      << " s (" << bytes / 1e6 << " MB)\n";
  return {{"generate_clips", kGenerated},
          {"generate_ms_per_clip", 1e3 * generate_s / kGenerated},
          {"build_clips", kBuilt},
          {"build_threads", threads},
          {"build_s", build_s},
          {"build_clips_per_s", kBuilt / build_s},
          {"build_mb_per_clip", bytes / 1e6 / kBuilt},
          {"motion_minutes", report.motion_seconds / 60.0},
          {"projected_20000_s", 20000.0 * build_s / kBuilt},
          {"target_20000_s", 600.0}};
}

}  // namespace

const Benchmark& corpus_benchmark() {
  static const Benchmark b{"corpus",
                           "generate 200 corpus clips on one thread, then build a 400-clip corpus "
                           "folder on every thread (projects 20,000 clips)",
                           bench_corpus};
  return b;
}

}  // namespace umf::bench
