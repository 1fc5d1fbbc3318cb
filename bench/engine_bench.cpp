// `umf bench engine`: how close the engine's transformer comes to this machine's GEMM peak.
//
// In one run: Eigen's own float32 GEMM on a 512 x 512 x 512 product (the peak), then the forward,
// and the forward + backward, of a 512-wide, 9-layer SkipTransformer encoder (4 heads, FF 1024)
// on a batch of 2 x 300 tokens. FLOPs are the matrix-product FLOPs the engine counts
// (FlopCounter); a backward costs twice its forward, so training FLOPs = 3 x forward FLOPs.
#include <Eigen/Core>
#include <omp.h>
#include <vector>

#include "umf/bench/bench.h"
#include "umf/generator/nn/transformer.h"

namespace umf::bench {
namespace {

nlohmann::json bench_engine(const BenchOptions& options, std::ostream& log) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  const int threads = omp_get_max_threads();
  const double peak = gemm_peak_gflops(options.repeats);
  log << "engine: " << threads << " thread(s), Eigen GEMM 512^3 peak " << peak << " GFLOP/s\n";

  nn::TransformerDims dims;
  dims.C = 512;
  dims.H = 4;
  dims.FF = 1024;
  dims.dropout = 0.1f;
  constexpr int B = 2, T = 300, L = 9;
  nn::ParamStore store;
  const nn::SkipEncoder net = nn::add_skip_encoder(store, "bench", dims, L);
  store.allocate();
  nn::Rng rng(1);
  store.initialise(rng);
  std::vector<float> x(size_t{B} * T * dims.C), dout(x.size()), dx(x.size());
  for (float& v : x) v = rng.normal();
  for (float& v : dout) v = rng.normal();
  const int lengths[B] = {T, T - 40};
  nn::SkipEncoderActs acts;
  nn::TransformerScratch scratch;

  nn::FlopCounter counter;
  nn::skip_encoder_forward(acts, x.data(), lengths, store, net, B, T, {}, &counter);  // warm-up
  const double forward_flops = counter.flops;
  const double forward_s = median_seconds(options.repeats, [&] {
    nn::skip_encoder_forward(acts, x.data(), lengths, store, net, B, T, {});
  });
  nn::Rng dropout_rng(2);
  const double train_s = median_seconds(options.repeats, [&] {
    nn::skip_encoder_forward(acts, x.data(), lengths, store, net, B, T, {true, &dropout_rng});
    store.zero_grad();
    std::fill(dx.begin(), dx.end(), 0.f);
    nn::skip_encoder_backward(dx.data(), store, scratch, dout.data(), acts, x.data(), lengths, net,
                              B, T);
  });
  const double forward_gflops = forward_flops / forward_s / 1e9;
  const double train_gflops = 3.0 * forward_flops / train_s / 1e9;
  log << "engine: SkipTransformer 512 x 9 layers on 2 x 300 tokens: " << forward_flops / 1e9
      << " GFLOP per forward; forward " << forward_s * 1e3 << " ms (" << forward_gflops
      << " GFLOP/s, " << forward_gflops / peak << " of peak); forward+backward " << train_s * 1e3
      << " ms (" << train_gflops << " GFLOP/s, " << train_gflops / peak << " of peak)\n";
  return {{"threads", threads},
          {"gemm_peak_gflops", peak},
          {"forward_gflop", forward_flops / 1e9},
          {"forward_ms", forward_s * 1e3},
          {"forward_gflops", forward_gflops},
          {"forward_ratio", forward_gflops / peak},
          {"train_ms", train_s * 1e3},
          {"train_gflops", train_gflops},
          {"train_ratio", train_gflops / peak}};
}

}  // namespace

double gemm_peak_gflops(int repeats) {
  constexpr int n = 512;
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Matrix a = Matrix::Random(n, n), b = Matrix::Random(n, n);
  Matrix c(n, n);
  c.noalias() = a * b;  // warm-up
  const double seconds = median_seconds(repeats * 4, [&] { c.noalias() = a * b; });
  return 2.0 * n * n * n / seconds / 1e9;
}

const Benchmark& engine_benchmark() {
  static const Benchmark b{"engine",
                           "GEMM peak vs a 512-wide 9-layer SkipTransformer forward and training "
                           "step on 2 x 300 tokens",
                           bench_engine};
  return b;
}

}  // namespace umf::bench
