// Embeddings: learned positional embedding and the sinusoidal timestep embedding.
//
// Dimensions: B = batch, T = tokens, C = channels, T_max = rows of the positional table,
// half = C / 2 frequencies.
#include <cassert>
#include <cmath>

#include "nn/ops_internal.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

using internal::at;

// ---------------------------------------------------------------------------------------------
// learned positional embedding

void pos_embedding_forward(float* out, const float* inp, const float* wpe, int B, int T, int C) {
  assert(out != nullptr && wpe != nullptr && B >= 0 && T >= 0 && C > 0);
  const int rows = B * T;
#pragma omp parallel for schedule(static) if (static_cast<long>(rows) * C >= internal::kParallelMinElements)
  for (int r = 0; r < rows; ++r) {
    const float* pos = wpe + at(r % T, C);
    float* y = out + at(r, C);
    if (inp != nullptr) {
      const float* x = inp + at(r, C);
      for (int c = 0; c < C; ++c) y[c] = x[c] + pos[c];
    } else {
      for (int c = 0; c < C; ++c) y[c] = pos[c];
    }
  }
}

void pos_embedding_backward(float* dinp, float* dwpe, const float* dout, int B, int T, int C) {
  assert(dout != nullptr && B >= 0 && T >= 0 && C > 0);
  const bool parallel = static_cast<long>(B) * T * C >= internal::kParallelMinElements;
  // out[b,t] = inp[b,t] + wpe[t]  =>  dinp[b,t] += dout[b,t]
  if (dinp != nullptr) {
    const long n = static_cast<long>(B) * T * C;
#pragma omp parallel for schedule(static) if (parallel)
    for (long i = 0; i < n; ++i) dinp[i] += dout[i];
  }
  // out[b,t] = inp[b,t] + wpe[t]  =>  dwpe[t] += sum_b dout[b,t] (b in order; threads own t)
  if (dwpe != nullptr) {
#pragma omp parallel for schedule(static) if (parallel)
    for (int t = 0; t < T; ++t) {
      float* dpos = dwpe + at(t, C);
      for (int c = 0; c < C; ++c) {
        double acc = 0.0;
        for (int b = 0; b < B; ++b) acc += dout[at(static_cast<long>(b) * T + t, C) + c];
        dpos[c] += static_cast<float>(acc);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// sinusoidal timestep embedding

namespace {

// freq_i = exp(-ln(max_period) * i / (half - freq_shift)), in float like diffusers
float timestep_frequency(int i, int half, float freq_shift, float max_period) {
  const float exponent = -std::log(max_period) * static_cast<float>(i);
  return std::exp(exponent / (static_cast<float>(half) - freq_shift));
}

}  // namespace

void timestep_embedding_forward(float* out, const float* t, int B, int C, bool flip_sin_to_cos,
                                float freq_shift, float max_period) {
  assert(out != nullptr && t != nullptr && B >= 0 && C >= 2);
  const int half = C / 2;
  assert(static_cast<float>(half) != freq_shift);
  // [cos | sin] when flipped, else [sin | cos]
  const int cos_offset = flip_sin_to_cos ? 0 : half;
  const int sin_offset = flip_sin_to_cos ? half : 0;
  for (int b = 0; b < B; ++b) {
    float* y = out + at(b, C);
    for (int i = 0; i < half; ++i) {
      const float arg = t[b] * timestep_frequency(i, half, freq_shift, max_period);
      y[cos_offset + i] = std::cos(arg);
      y[sin_offset + i] = std::sin(arg);
    }
    if (C % 2 == 1) y[C - 1] = 0.f;  // zero pad
  }
}

void timestep_embedding_backward(float* dt, const float* dout, const float* t, int B, int C,
                                 bool flip_sin_to_cos, float freq_shift, float max_period) {
  assert(dt != nullptr && dout != nullptr && t != nullptr && B >= 0 && C >= 2);
  const int half = C / 2;
  const int cos_offset = flip_sin_to_cos ? 0 : half;
  const int sin_offset = flip_sin_to_cos ? half : 0;
  for (int b = 0; b < B; ++b) {
    const float* dy = dout + at(b, C);
    // y = cos(t f), y' = sin(t f)  =>  dt += f (-sin(t f) dy + cos(t f) dy')
    double acc = 0.0;
    for (int i = 0; i < half; ++i) {
      const float f = timestep_frequency(i, half, freq_shift, max_period);
      const float arg = t[b] * f;
      acc += static_cast<double>(f) *
             (-std::sin(arg) * dy[cos_offset + i] + std::cos(arg) * dy[sin_offset + i]);
    }
    dt[b] += static_cast<float>(acc);
  }
}

}  // namespace umf::nn
