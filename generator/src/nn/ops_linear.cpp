// linear (torch.nn.Linear) forward / backward through Eigen's GEMM, and its naive reference.
//
// Dimensions: N = rows (B*T), C = input channels, OC = output channels.
#include <cassert>

#include "nn/ops_internal.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

namespace internal {

void column_sum_add(float* dst, const float* src, int N, int C) {
  assert(dst != nullptr && src != nullptr && N >= 0 && C >= 0);
  // threads own blocks of kBlock columns; each block walks the rows in order
  constexpr int kBlock = 64;
  const int num_blocks = (C + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= kParallelMinElements)
  for (int block = 0; block < num_blocks; ++block) {
    const int c0 = block * kBlock;
    const int c1 = c0 + kBlock < C ? c0 + kBlock : C;
    double acc[kBlock] = {};
    for (int n = 0; n < N; ++n) {
      const float* row = src + at(n, C);
      for (int c = c0; c < c1; ++c) acc[c - c0] += row[c];
    }
    for (int c = c0; c < c1; ++c) dst[c] += static_cast<float>(acc[c - c0]);
  }
}

}  // namespace internal

using internal::MapConstRM;
using internal::MapRM;

void linear_forward(float* out, const float* inp, const float* w, const float* b, int N, int C,
                    int OC) {
  assert(out != nullptr && inp != nullptr && w != nullptr && N >= 0 && C > 0 && OC > 0);
  MapRM out_m(out, N, OC);
  const MapConstRM inp_m(inp, N, C);
  const MapConstRM w_m(w, OC, C);
  // out = inp @ w^T
  out_m.noalias() = inp_m * w_m.transpose();
  // out += b (broadcast over rows)
  if (b != nullptr) {
    const Eigen::Map<const Eigen::RowVectorXf> b_v(b, OC);
    out_m.rowwise() += b_v;
  }
}

void linear_backward(float* dinp, float* dw, float* db, const float* dout, const float* inp,
                     const float* w, int N, int C, int OC) {
  assert(dout != nullptr && N >= 0 && C > 0 && OC > 0);
  const MapConstRM dout_m(dout, N, OC);
  // out = inp @ w^T  =>  dinp += dout @ w
  if (dinp != nullptr) {
    assert(w != nullptr);
    MapRM dinp_m(dinp, N, C);
    dinp_m.noalias() += dout_m * MapConstRM(w, OC, C);
  }
  // out = inp @ w^T  =>  dw += dout^T @ inp
  if (dw != nullptr) {
    assert(inp != nullptr);
    MapRM dw_m(dw, OC, C);
    dw_m.noalias() += dout_m.transpose() * MapConstRM(inp, N, C);
  }
  // out += b  =>  db += sum over rows of dout
  if (db != nullptr) internal::column_sum_add(db, dout, N, OC);
}

void linear_forward_naive(float* out, const float* inp, const float* w, const float* b, int N,
                          int C, int OC) {
  assert(out != nullptr && inp != nullptr && w != nullptr);
  for (int n = 0; n < N; ++n) {
    for (int o = 0; o < OC; ++o) {
      double acc = b != nullptr ? b[o] : 0.0;
      for (int c = 0; c < C; ++c) acc += static_cast<double>(inp[n * C + c]) * w[o * C + c];
      out[n * OC + o] = static_cast<float>(acc);
    }
  }
}

void linear_backward_naive(float* dinp, float* dw, float* db, const float* dout, const float* inp,
                           const float* w, int N, int C, int OC) {
  assert(dout != nullptr);
  if (dinp != nullptr) {
    for (int n = 0; n < N; ++n) {
      for (int c = 0; c < C; ++c) {
        double acc = 0.0;
        for (int o = 0; o < OC; ++o) acc += static_cast<double>(dout[n * OC + o]) * w[o * C + c];
        dinp[n * C + c] += static_cast<float>(acc);
      }
    }
  }
  if (dw != nullptr) {
    for (int o = 0; o < OC; ++o) {
      for (int c = 0; c < C; ++c) {
        double acc = 0.0;
        for (int n = 0; n < N; ++n) acc += static_cast<double>(dout[n * OC + o]) * inp[n * C + c];
        dw[o * C + c] += static_cast<float>(acc);
      }
    }
  }
  if (db != nullptr) {
    for (int o = 0; o < OC; ++o) {
      double acc = 0.0;
      for (int n = 0; n < N; ++n) acc += dout[n * OC + o];
      db[o] += static_cast<float>(acc);
    }
  }
}

}  // namespace umf::nn
