// Layout ops: concat / split along the token and channel axes, and the token-grid pyramid
// (2x2 average pooling, nearest 2x upsampling) of P-Flow.
//
// Dimensions: B = batch, T1, T2 = token counts of the two parts, N = rows, C1, C2 = channel
// counts of the two parts, C = channels, S = side of the fine token grid (S*S tokens),
// s = S/2 = side of the coarse grid.
#include <cassert>
#include <cstring>

#include "nn/ops_internal.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

using internal::at;

namespace {

// dst[i] += src[i] for i < n
void add_into(float* dst, const float* src, size_t n) {
  for (size_t i = 0; i < n; ++i) dst[i] += src[i];
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// token axis: each sample is T1 rows of a then T2 rows of b, so a copy per sample and part

void concat_tokens_forward(float* out, const float* a, const float* b, int B, int T1, int T2,
                           int C) {
  assert(out != nullptr && a != nullptr && b != nullptr && B >= 0 && T1 >= 0 && T2 >= 0);
  const size_t na = at(T1, C), nb = at(T2, C);
  for (int s = 0; s < B; ++s) {
    float* y = out + static_cast<size_t>(s) * (na + nb);
    std::memcpy(y, a + s * na, na * sizeof(float));
    std::memcpy(y + na, b + s * nb, nb * sizeof(float));
  }
}

void concat_tokens_backward(float* da, float* db, const float* dout, int B, int T1, int T2,
                            int C) {
  assert(dout != nullptr && B >= 0 && T1 >= 0 && T2 >= 0);
  const size_t na = at(T1, C), nb = at(T2, C);
  for (int s = 0; s < B; ++s) {
    const float* dy = dout + static_cast<size_t>(s) * (na + nb);
    // out[s] = [a[s]; b[s]]  =>  da[s] += dout[s][:T1], db[s] += dout[s][T1:]
    if (da != nullptr) add_into(da + s * na, dy, na);
    if (db != nullptr) add_into(db + s * nb, dy + na, nb);
  }
}

void split_tokens_forward(float* a, float* b, const float* inp, int B, int T1, int T2, int C) {
  assert(a != nullptr && b != nullptr && inp != nullptr && B >= 0 && T1 >= 0 && T2 >= 0);
  const size_t na = at(T1, C), nb = at(T2, C);
  for (int s = 0; s < B; ++s) {
    const float* x = inp + static_cast<size_t>(s) * (na + nb);
    std::memcpy(a + s * na, x, na * sizeof(float));
    std::memcpy(b + s * nb, x + na, nb * sizeof(float));
  }
}

void split_tokens_backward(float* dinp, const float* da, const float* db, int B, int T1, int T2,
                           int C) {
  assert(dinp != nullptr && B >= 0 && T1 >= 0 && T2 >= 0);
  const size_t na = at(T1, C), nb = at(T2, C);
  for (int s = 0; s < B; ++s) {
    float* dx = dinp + static_cast<size_t>(s) * (na + nb);
    // a[s] = inp[s][:T1], b[s] = inp[s][T1:]  =>  dinp[s] += [da[s]; db[s]]
    if (da != nullptr) add_into(dx, da + s * na, na);
    if (db != nullptr) add_into(dx + na, db + s * nb, nb);
  }
}

// ---------------------------------------------------------------------------------------------
// channel axis: each row is C1 values of a then C2 values of b

void concat_channels_forward(float* out, const float* a, const float* b, int N, int C1, int C2) {
  assert(out != nullptr && a != nullptr && b != nullptr && N >= 0 && C1 >= 0 && C2 >= 0);
  const int C = C1 + C2;
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= internal::kParallelMinElements)
  for (int n = 0; n < N; ++n) {
    std::memcpy(out + at(n, C), a + at(n, C1), at(1, C1) * sizeof(float));
    std::memcpy(out + at(n, C) + C1, b + at(n, C2), at(1, C2) * sizeof(float));
  }
}

void concat_channels_backward(float* da, float* db, const float* dout, int N, int C1, int C2) {
  assert(dout != nullptr && N >= 0 && C1 >= 0 && C2 >= 0);
  const int C = C1 + C2;
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= internal::kParallelMinElements)
  for (int n = 0; n < N; ++n) {
    // out[n] = [a[n], b[n]]  =>  da[n] += dout[n][:C1], db[n] += dout[n][C1:]
    if (da != nullptr) add_into(da + at(n, C1), dout + at(n, C), at(1, C1));
    if (db != nullptr) add_into(db + at(n, C2), dout + at(n, C) + C1, at(1, C2));
  }
}

void split_channels_forward(float* a, float* b, const float* inp, int N, int C1, int C2) {
  assert(a != nullptr && b != nullptr && inp != nullptr && N >= 0 && C1 >= 0 && C2 >= 0);
  const int C = C1 + C2;
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= internal::kParallelMinElements)
  for (int n = 0; n < N; ++n) {
    std::memcpy(a + at(n, C1), inp + at(n, C), at(1, C1) * sizeof(float));
    std::memcpy(b + at(n, C2), inp + at(n, C) + C1, at(1, C2) * sizeof(float));
  }
}

void split_channels_backward(float* dinp, const float* da, const float* db, int N, int C1,
                             int C2) {
  assert(dinp != nullptr && N >= 0 && C1 >= 0 && C2 >= 0);
  const int C = C1 + C2;
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= internal::kParallelMinElements)
  for (int n = 0; n < N; ++n) {
    // a[n] = inp[n][:C1], b[n] = inp[n][C1:]  =>  dinp[n] += [da[n], db[n]]
    if (da != nullptr) add_into(dinp + at(n, C), da + at(n, C1), at(1, C1));
    if (db != nullptr) add_into(dinp + at(n, C) + C1, db + at(n, C2), at(1, C2));
  }
}

// ---------------------------------------------------------------------------------------------
// token-grid pyramid: fine token (r, c) = r * S + c lies in coarse token (r/2) * s + c/2

void avg_pool2x2_forward(float* out, const float* inp, int B, int S, int C) {
  assert(out != nullptr && inp != nullptr && B >= 0 && S >= 2 && S % 2 == 0 && C > 0);
  const int s = S / 2;
  for (int b = 0; b < B; ++b) {
    const float* x = inp + at(static_cast<long>(b) * S * S, C);
    float* y = out + at(static_cast<long>(b) * s * s, C);
    for (int r = 0; r < s; ++r) {
      for (int q = 0; q < s; ++q) {
        // the four fine tokens of block (r, q)
        const float* x00 = x + at((2 * r) * S + 2 * q, C);
        const float* x01 = x00 + C;
        const float* x10 = x00 + at(S, C);
        const float* x11 = x10 + C;
        float* yb = y + at(r * s + q, C);
        for (int c = 0; c < C; ++c) yb[c] = 0.25f * (x00[c] + x01[c] + x10[c] + x11[c]);
      }
    }
  }
}

void avg_pool2x2_backward(float* dinp, const float* dout, int B, int S, int C) {
  assert(dinp != nullptr && dout != nullptr && B >= 0 && S >= 2 && S % 2 == 0 && C > 0);
  const int s = S / 2;
  for (int b = 0; b < B; ++b) {
    float* dx = dinp + at(static_cast<long>(b) * S * S, C);
    const float* dy = dout + at(static_cast<long>(b) * s * s, C);
    for (int r = 0; r < S; ++r) {
      for (int q = 0; q < S; ++q) {
        // out[block] = 0.25 * sum of its four tokens  =>  dinp[token] += 0.25 * dout[block]
        const float* dyb = dy + at((r / 2) * s + q / 2, C);
        float* dxt = dx + at(r * S + q, C);
        for (int c = 0; c < C; ++c) dxt[c] += 0.25f * dyb[c];
      }
    }
  }
}

void upsample_nearest2x_forward(float* out, const float* inp, int B, int S, int C) {
  assert(out != nullptr && inp != nullptr && B >= 0 && S >= 2 && S % 2 == 0 && C > 0);
  const int s = S / 2;
  for (int b = 0; b < B; ++b) {
    const float* x = inp + at(static_cast<long>(b) * s * s, C);
    float* y = out + at(static_cast<long>(b) * S * S, C);
    for (int r = 0; r < S; ++r) {
      for (int q = 0; q < S; ++q) {
        std::memcpy(y + at(r * S + q, C), x + at((r / 2) * s + q / 2, C), at(1, C) * sizeof(float));
      }
    }
  }
}

void upsample_nearest2x_backward(float* dinp, const float* dout, int B, int S, int C) {
  assert(dinp != nullptr && dout != nullptr && B >= 0 && S >= 2 && S % 2 == 0 && C > 0);
  const int s = S / 2;
  for (int b = 0; b < B; ++b) {
    float* dx = dinp + at(static_cast<long>(b) * s * s, C);
    const float* dy = dout + at(static_cast<long>(b) * S * S, C);
    for (int r = 0; r < s; ++r) {
      for (int q = 0; q < s; ++q) {
        // out[token] = inp[block]  =>  dinp[block] += sum of dout over its four tokens
        const float* dy00 = dy + at((2 * r) * S + 2 * q, C);
        const float* dy01 = dy00 + C;
        const float* dy10 = dy00 + at(S, C);
        const float* dy11 = dy10 + C;
        float* dxb = dx + at(r * s + q, C);
        for (int c = 0; c < C; ++c) dxb[c] += (dy00[c] + dy01[c]) + (dy10[c] + dy11[c]);
      }
    }
  }
}

}  // namespace umf::nn
