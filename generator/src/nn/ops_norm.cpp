// layernorm (torch.nn.LayerNorm(C), eps 1e-5) forward / backward, one row per token.
//
// Dimensions: N = rows (B*T), C = channels.
#include <cassert>
#include <cmath>

#include "nn/ops_internal.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

using internal::at;

void layernorm_forward(float* out, float* mean, float* rstd, const float* inp, const float* weight,
                       const float* bias, int N, int C) {
  assert(out != nullptr && mean != nullptr && rstd != nullptr && inp != nullptr);
  assert(weight != nullptr && bias != nullptr && C > 0);
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= internal::kParallelMinElements)
  for (int n = 0; n < N; ++n) {
    const float* x = inp + at(n, C);
    float* y = out + at(n, C);
    // mean and biased variance of the row, in double
    double sum = 0.0;
    for (int c = 0; c < C; ++c) sum += x[c];
    const double m = sum / C;
    double sq = 0.0;
    for (int c = 0; c < C; ++c) sq += (x[c] - m) * (x[c] - m);
    const double s = 1.0 / std::sqrt(sq / C + static_cast<double>(kLayerNormEps));
    // y = (x - mean) * rstd * weight + bias
    const float mf = static_cast<float>(m);
    const float sf = static_cast<float>(s);
    for (int c = 0; c < C; ++c) y[c] = (x[c] - mf) * sf * weight[c] + bias[c];
    mean[n] = mf;
    rstd[n] = sf;
  }
}

void layernorm_backward(float* dinp, float* dweight, float* dbias, const float* dout,
                        const float* inp, const float* weight, const float* mean, const float* rstd,
                        int N, int C) {
  assert(dout != nullptr && inp != nullptr && weight != nullptr);
  assert(mean != nullptr && rstd != nullptr && C > 0);
  const bool parallel = static_cast<long>(N) * C >= internal::kParallelMinElements;
  // y = xhat * weight + bias, xhat = (x - mean) * rstd  =>
  // dinp += rstd * (dxhat - mean(dxhat) - xhat * mean(dxhat * xhat)), dxhat = dout * weight
  if (dinp != nullptr) {
#pragma omp parallel for schedule(static) if (parallel)
    for (int n = 0; n < N; ++n) {
      const float* x = inp + at(n, C);
      const float* dy = dout + at(n, C);
      float* dx = dinp + at(n, C);
      const float m = mean[n];
      const float s = rstd[n];
      double dxhat_sum = 0.0;
      double dxhat_xhat_sum = 0.0;
      for (int c = 0; c < C; ++c) {
        const float xhat = (x[c] - m) * s;
        const float dxhat = dy[c] * weight[c];
        dxhat_sum += dxhat;
        dxhat_xhat_sum += static_cast<double>(dxhat) * xhat;
      }
      const float dxhat_mean = static_cast<float>(dxhat_sum / C);
      const float dxhat_xhat_mean = static_cast<float>(dxhat_xhat_sum / C);
      for (int c = 0; c < C; ++c) {
        const float xhat = (x[c] - m) * s;
        const float dxhat = dy[c] * weight[c];
        dx[c] += s * (dxhat - dxhat_mean - xhat * dxhat_xhat_mean);
      }
    }
  }
  // y = xhat * weight + bias  =>  dweight += sum_n dout * xhat, dbias += sum_n dout
  // (threads own column blocks and walk the rows in order: the same sums for any thread count)
  if (dweight != nullptr || dbias != nullptr) {
    constexpr int kBlock = 64;
    const int num_blocks = (C + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (parallel)
    for (int block = 0; block < num_blocks; ++block) {
      const int c0 = block * kBlock;
      const int c1 = c0 + kBlock < C ? c0 + kBlock : C;
      double acc_w[kBlock] = {};
      double acc_b[kBlock] = {};
      for (int n = 0; n < N; ++n) {
        const float* x = inp + at(n, C);
        const float* dy = dout + at(n, C);
        const float m = mean[n];
        const float s = rstd[n];
        for (int c = c0; c < c1; ++c) {
          acc_w[c - c0] += static_cast<double>(dy[c]) * ((x[c] - m) * s);
          acc_b[c - c0] += dy[c];
        }
      }
      for (int c = c0; c < c1; ++c) {
        if (dweight != nullptr) dweight[c] += static_cast<float>(acc_w[c - c0]);
        if (dbias != nullptr) dbias[c] += static_cast<float>(acc_b[c - c0]);
      }
    }
  }
}

}  // namespace umf::nn
