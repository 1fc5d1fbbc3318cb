// linear (torch.nn.Linear) forward / backward through Eigen's GEMM, and its naive reference.
//
// Dimensions: N = rows (B*T), C = input channels, OC = output channels.
#include <cassert>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#include <immintrin.h>
#define UMF_SMALL_ROWS_KERNEL 1
#endif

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

#if UMF_SMALL_ROWS_KERNEL
namespace {

// Sampling multiplies a few rows (7 to 38 tokens x the guided pair) by large weight matrices.
// Eigen packs both operands into blocks on every call, which at so few rows costs as much
// memory traffic as the product itself, and splits the rows (not the columns) across threads.
// This kernel reads every weight once, straight from its row-major layout: out[n, o] is the
// dot product of inp row n with w row o, kRows x kCols of them at a time in vector registers
// (kCols weight rows stay in L1 while every block of input rows passes them).
float sum_8(__m256 v) {
  __m128 sum = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  sum = _mm_hadd_ps(sum, sum);
  sum = _mm_hadd_ps(sum, sum);
  return _mm_cvtss_f32(sum);
}

#if defined(__AVX512F__)
using Vec = __m512;
constexpr int kLanes = 16;
constexpr int kRows = 2;
constexpr int kCols = 12;  // 2 x 12 beat 2 x 6, 4 x 6 and 3 x 8 on the VM (streaming weights)
Vec vec_zero() { return _mm512_setzero_ps(); }
Vec vec_load(const float* p) { return _mm512_loadu_ps(p); }
Vec vec_fmadd(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
// (two halves through sum_8, as the AVX2 path sums)
float vec_sum(Vec v) {
  const __m256 high = _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1));
  return sum_8(_mm256_add_ps(_mm512_castps512_ps256(v), high));
}
#else
using Vec = __m256;
constexpr int kLanes = 8;
constexpr int kRows = 2;
constexpr int kCols = 6;  // 12 accumulators + 6 weight vectors of the 16 registers
Vec vec_zero() { return _mm256_setzero_ps(); }
Vec vec_load(const float* p) { return _mm256_loadu_ps(p); }
Vec vec_fmadd(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
float vec_sum(Vec v) { return sum_8(v); }
#endif

// out[R, Cols] (row stride OC) = inp[R, C] (row stride C) @ w[Cols, C]^T; C % kLanes == 0.
// Each output accumulates over c in the same order whatever R and Cols are, so a row's result
// does not depend on how many rows are multiplied with it.
template <int R, int Cols>
void dot_block(float* out, const float* inp, const float* w, int C, int OC) {
  Vec acc[R][Cols];
  for (int r = 0; r < R; ++r)
    for (int o = 0; o < Cols; ++o) acc[r][o] = vec_zero();
  for (int c = 0; c < C; c += kLanes) {
    Vec w_v[Cols];
    for (int o = 0; o < Cols; ++o) w_v[o] = vec_load(w + at(o, C) + c);
    for (int r = 0; r < R; ++r) {
      const Vec x_v = vec_load(inp + at(r, C) + c);
      for (int o = 0; o < Cols; ++o) acc[r][o] = vec_fmadd(x_v, w_v[o], acc[r][o]);
    }
  }
  for (int r = 0; r < R; ++r)
    for (int o = 0; o < Cols; ++o) out[at(r, OC) + o] = vec_sum(acc[r][o]);
}

// out[N, Cols] for one block of Cols output channels, all rows.
template <int Cols>
void dot_column_block(float* out, const float* inp, const float* w, int N, int C, int OC) {
  int n = 0;
  for (; n + kRows <= N; n += kRows)
    dot_block<kRows, Cols>(out + at(n, OC), inp + at(n, C), w, C, OC);
  for (; n < N; ++n) dot_block<1, Cols>(out + at(n, OC), inp + at(n, C), w, C, OC);
}

// linear_forward multiplies at most this many rows with this kernel instead of Eigen's GEMM
// (C a multiple of the vector width). On the 2-core VM, streaming weights as a sampler does
// (docs/BENCHMARKS.md, Engine): 2.6x Eigen at 14 rows, 1.6x at 38, even at about 130.
constexpr int kSmallRowsMax = 96;

bool use_small_rows_kernel(int N, int C) { return N <= kSmallRowsMax && C % kLanes == 0; }

// out[N, OC] = inp[N, C] @ w[OC, C]^T; threads own blocks of output channels (whole rows of w).
void linear_small_rows(float* out, const float* inp, const float* w, int N, int C, int OC) {
  const int num_blocks = OC / kCols;
  const bool parallel = static_cast<long>(N) * C * OC >= (1L << 20);
#pragma omp parallel for schedule(static) if (parallel)
  for (int block = 0; block < num_blocks; ++block) {
    const int o = block * kCols;
    dot_column_block<kCols>(out + o, inp, w + at(o, C), N, C, OC);
  }
  for (int o = num_blocks * kCols; o < OC; ++o)
    dot_column_block<1>(out + o, inp, w + at(o, C), N, C, OC);
}

}  // namespace
#endif

}  // namespace internal

using internal::MapConstRM;
using internal::MapRM;

void linear_forward(float* out, const float* inp, const float* w, const float* b, int N, int C,
                    int OC) {
  assert(out != nullptr && inp != nullptr && w != nullptr && N >= 0 && C > 0 && OC > 0);
  MapRM out_m(out, N, OC);
  // out = inp @ w^T
#if UMF_SMALL_ROWS_KERNEL
  if (internal::use_small_rows_kernel(N, C))
    internal::linear_small_rows(out, inp, w, N, C, OC);
  else
#endif
    out_m.noalias() = MapConstRM(inp, N, C) * MapConstRM(w, OC, C).transpose();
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
