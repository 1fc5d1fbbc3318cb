// `umf bench engine`: how close the engine's transformer comes to this machine's GEMM peak.
//
// In one run: Eigen's own float32 GEMM on a 512 x 512 x 512 product (the peak), then the forward,
// and the forward + backward, of a 512-wide, 9-layer SkipTransformer encoder (4 heads, FF 1024)
// on a batch of 2 x 300 tokens. FLOPs are the matrix-product FLOPs the engine counts
// (FlopCounter); a backward costs twice its forward, so training FLOPs = 3 x forward FLOPs.
// Then sampling's few-row products (14 and 38 rows) by Eigen, by the engine's few-row kernel, and
// by that kernel on binary16 copies of the weights.
#include <Eigen/Core>
#include <omp.h>
#include <vector>

#include "umf/bench/bench.h"
#include "umf/generator/nn/half.h"
#include "umf/generator/nn/ops.h"
#include "umf/generator/nn/transformer.h"

namespace umf::bench {
namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Few-row products as a sampler makes them: `rows` rows through 40 distinct 1024 x 512 weight
// matrices in turn (80 MB of floats, more than the caches hold, as a sampler streams its
// layers), by Eigen's GEMM, by the engine's few-row kernel on the floats, and on binary16
// copies. GFLOP/s of each.
struct FewRows {
  double eigen = 0, kernel = 0, kernel_half = 0;
};
FewRows few_row_products(int rows, int repeats) {
  constexpr int kMatrices = 40, C = 512, OC = 1024;
  nn::Rng rng(7);
  std::vector<std::vector<float>> w(kMatrices, std::vector<float>(size_t{OC} * C));
  std::vector<std::vector<uint16_t>> w_half(kMatrices, std::vector<uint16_t>(size_t{OC} * C));
  for (int m = 0; m < kMatrices; ++m)
    for (size_t i = 0; i < w[m].size(); ++i) {
      w[m][i] = 0.05f * rng.normal();
      w_half[m][i] = nn::float_to_half(w[m][i]);
    }
  std::vector<float> x(static_cast<size_t>(rows) * C), out(static_cast<size_t>(rows) * OC);
  for (float& v : x) v = rng.normal();
  const double flops = 2.0 * rows * C * OC * kMatrices;
  const auto rate = [&](auto&& product) {
    product();  // warm-up
    return flops / median_seconds(repeats, product) / 1e9;
  };
  FewRows r;
  r.eigen = rate([&] {
    for (int m = 0; m < kMatrices; ++m)
      Eigen::Map<RowMajor>(out.data(), rows, OC).noalias() =
          Eigen::Map<const RowMajor>(x.data(), rows, C) *
          Eigen::Map<const RowMajor>(w[m].data(), OC, C).transpose();
  });
  r.kernel = rate([&] {
    for (int m = 0; m < kMatrices; ++m)
      nn::linear_forward(out.data(), x.data(), w[m].data(), nullptr, rows, C, OC);
  });
  r.kernel_half = rate([&] {
    for (int m = 0; m < kMatrices; ++m)
      nn::linear_forward(out.data(), x.data(), w[m].data(), nullptr, rows, C, OC,
                         w_half[m].data());
  });
  return r;
}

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
  nlohmann::json few_rows = nlohmann::json::object();
  for (const int rows : {14, 38}) {
    const FewRows r = few_row_products(rows, options.repeats);
    few_rows[std::to_string(rows)] = {
        {"eigen_gflops", r.eigen}, {"kernel_gflops", r.kernel}, {"half_gflops", r.kernel_half}};
    log << "engine: " << rows << " rows x 40 weight matrices 1024 x 512: Eigen " << r.eigen
        << " GFLOP/s, few-row kernel " << r.kernel << ", on binary16 weights " << r.kernel_half
        << "\n";
  }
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
          {"train_ratio", train_gflops / peak},
          {"few_rows", few_rows}};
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
