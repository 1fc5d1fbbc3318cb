// `umf bench vae`: encode + decode of one 300-frame person (deterministic encoding, inference
// mode) at the umf-release size (d 512, 9 layers, 4 heads, ff 1024, 16 x 64 latent) and at the
// bundled umf-small size, in milliseconds and GFLOP/s as a fraction of the GEMM peak measured in
// the same run. FLOPs are the matrix-product FLOPs the engine counts.
#include <omp.h>

#include <algorithm>
#include <vector>

#include "umf/bench/bench.h"
#include "umf/generator/vae/vae_model.h"

namespace umf::bench {
namespace {

constexpr int kFrames = 300;

struct VaeFigures {
  double ms = 0, gflop = 0, gflops = 0;
};

VaeFigures time_vae(const std::string& name, int repeats) {
  const vae::VaeConfig config =
      vae::read_vae_config(std::string(UMF_BENCH_MODELS_DIR) + "/configs/" + name + ".json");
  const vae::FeatureStats stats{std::vector<float>(kFeatureDim, 0.f),
                                std::vector<float>(kFeatureDim, 1.f)};
  const vae::VaeModel model = vae::make_vae_model(config, stats, false);
  nn::Rng rng(3);
  std::vector<float> x(size_t{kFrames} * kFeatureDim);
  for (float& v : x) v = rng.normal();
  const int T = std::min(kFrames, config.max_frames);
  vae::VaeActs acts;
  nn::FlopCounter flops;
  auto run = [&](nn::FlopCounter* counter) {
    vae::vae_encode(acts, x.data(), &T, model.store, model.vae, 1, T, false, {}, nullptr, counter);
    vae::vae_decode(acts, acts.z.data(), &T, model.store, model.vae, 1, T, {}, counter);
  };
  run(&flops);  // warm-up, and the FLOP count
  const double seconds = median_seconds(repeats, [&] { run(nullptr); });
  VaeFigures f;
  f.ms = seconds * 1e3;
  f.gflop = flops.flops / 1e9;
  f.gflops = f.gflop / seconds;
  return f;
}

nlohmann::json bench_vae(const BenchOptions& options, std::ostream& log) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  const double peak = gemm_peak_gflops(options.repeats);
  log << "vae: " << omp_get_max_threads() << " thread(s), Eigen GEMM 512^3 peak " << peak
      << " GFLOP/s\n";
  nlohmann::json out = {{"threads", omp_get_max_threads()}, {"gemm_peak_gflops", peak},
                        {"frames", kFrames}};
  for (const char* name : {"umf-release", "umf-small"}) {
    const VaeFigures f = time_vae(name, std::max(3, options.repeats));
    log << "vae " << name << ": encode + decode of one " << kFrames << "-frame person "
        << f.ms << " ms, " << f.gflop << " GFLOP, " << f.gflops << " GFLOP/s ("
        << f.gflops / peak << " of peak)\n";
    const std::string key = std::string(name) == "umf-release" ? "release" : "small";
    out[key + "_ms"] = f.ms;
    out[key + "_gflop"] = f.gflop;
    out[key + "_gflops"] = f.gflops;
    out[key + "_ratio_of_peak"] = f.gflops / peak;
  }
  return out;
}

}  // namespace

const Benchmark& vae_benchmark() {
  static const Benchmark b{"vae",
                           "VAE encode + decode of one 300-frame person at umf-release and "
                           "umf-small size, against the GEMM peak",
                           bench_vae};
  return b;
}

}  // namespace umf::bench
