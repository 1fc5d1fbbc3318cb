// Elementwise ops: activations (GELU, SiLU, ReLU), dropout, residual add, VAE reparameterisation.
//
// Dimensions: n = element count (any shape, flattened).
#include <unsupported/Eigen/SpecialFunctions>

#include <algorithm>
#include <cassert>
#include <cmath>

#include "nn/ops_internal.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

namespace {

constexpr float kInvSqrt2 = 0.70710678118654752440f;
constexpr float kInvSqrt2Pi = 0.39894228040143267794f;

bool run_parallel(int n) { return n >= internal::kParallelMinElements; }

using ArrayMap = Eigen::Map<Eigen::ArrayXf>;
using ConstArrayMap = Eigen::Map<const Eigen::ArrayXf>;

// Phi(x) = (1 + erf(x / sqrt 2)) / 2 for n elements, through Eigen's vectorised erf (within
// 1e-6 of the double-precision value; std::erf, one element at a time, cost about a fifth of a
// umf-release sample once the products were fast: docs/BENCHMARKS.md, Generation).
void normal_cdf(float* out, const float* x, int n) {
  const ConstArrayMap x_a(x, n);
  ArrayMap(out, n) = 0.5f * (1.f + (x_a * kInvSqrt2).erf());
}

// Runs f(begin, count) over [0, n) in blocks of at most kBlock, the blocks shared by the threads
// when n is large.
constexpr int kBlock = 4096;
template <typename F>
void for_blocks(int n, F f) {
  const int blocks = (n + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int b = 0; b < blocks; ++b) f(b * kBlock, std::min(kBlock, n - b * kBlock));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// GELU

void gelu_forward(float* out, const float* inp, int n) {
  assert(out != nullptr && inp != nullptr && n >= 0);
  for_blocks(n, [&](int begin, int count) {
    // out = x * Phi(x)
    normal_cdf(out + begin, inp + begin, count);
    ArrayMap(out + begin, count) *= ConstArrayMap(inp + begin, count);
  });
}

void gelu_backward(float* dinp, const float* dout, const float* inp, int n) {
  assert(dinp != nullptr && dout != nullptr && inp != nullptr && n >= 0);
  for_blocks(n, [&](int begin, int count) {
    // out = x * Phi(x)  =>  dout/dx = Phi(x) + x * phi(x)
    float cdf[kBlock];
    normal_cdf(cdf, inp + begin, count);
    for (int i = 0; i < count; ++i) {
      const float x = inp[begin + i];
      const float pdf = kInvSqrt2Pi * std::exp(-0.5f * x * x);
      dinp[begin + i] += dout[begin + i] * (cdf[i] + x * pdf);
    }
  });
}

// ---------------------------------------------------------------------------------------------
// SiLU

void silu_forward(float* out, const float* inp, int n) {
  assert(out != nullptr && inp != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) {
    const float x = inp[i];
    out[i] = x / (1.f + std::exp(-x));
  }
}

void silu_backward(float* dinp, const float* dout, const float* inp, int n) {
  assert(dinp != nullptr && dout != nullptr && inp != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) {
    // out = x * s(x)  =>  dout/dx = s (1 + x (1 - s))
    const float x = inp[i];
    const float s = 1.f / (1.f + std::exp(-x));
    dinp[i] += dout[i] * s * (1.f + x * (1.f - s));
  }
}

// ---------------------------------------------------------------------------------------------
// ReLU

void relu_forward(float* out, const float* inp, int n) {
  assert(out != nullptr && inp != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) out[i] = inp[i] > 0.f ? inp[i] : 0.f;
}

void relu_backward(float* dinp, const float* dout, const float* inp, int n) {
  assert(dinp != nullptr && dout != nullptr && inp != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) {
    // out = max(x, 0)  =>  dinp += dout where x > 0
    if (inp[i] > 0.f) dinp[i] += dout[i];
  }
}

// ---------------------------------------------------------------------------------------------
// dropout

void dropout_forward(float* out, float* mask, const float* inp, int n, float p, bool train,
                     Rng& rng) {
  assert(out != nullptr && mask != nullptr && inp != nullptr && n >= 0);
  assert(p >= 0.f && p < 1.f);
  // eval, or nothing to drop: identity
  if (!train || p == 0.f) {
    for (int i = 0; i < n; ++i) {
      mask[i] = 1.f;
      out[i] = inp[i];
    }
    return;
  }
  // keep with probability 1 - p, scale kept values by 1 / (1 - p); one draw per element, in order
  const float scale = 1.f / (1.f - p);
  for (int i = 0; i < n; ++i) {
    mask[i] = rng.uniform() >= p ? scale : 0.f;
    out[i] = inp[i] * mask[i];
  }
}

void dropout_backward(float* dinp, const float* dout, const float* mask, int n) {
  assert(dinp != nullptr && dout != nullptr && mask != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) {
    // out = inp * mask  =>  dinp += dout * mask
    dinp[i] += dout[i] * mask[i];
  }
}

// ---------------------------------------------------------------------------------------------
// residual

void residual_forward(float* out, const float* a, const float* b, int n) {
  assert(out != nullptr && a != nullptr && b != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) out[i] = a[i] + b[i];
}

void residual_backward(float* da, float* db, const float* dout, int n) {
  assert(da != nullptr && db != nullptr && dout != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) {
    // out = a + b  =>  da += dout, db += dout
    const float g = dout[i];
    da[i] += g;
    db[i] += g;
  }
}

// ---------------------------------------------------------------------------------------------
// VAE reparameterisation

void vae_sample_forward(float* z, const float* mu, const float* logvar, const float* eps, int n) {
  assert(z != nullptr && mu != nullptr && logvar != nullptr && eps != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) z[i] = mu[i] + std::exp(0.5f * logvar[i]) * eps[i];
}

void vae_sample_backward(float* dmu, float* dlogvar, const float* dz, const float* logvar,
                         const float* eps, int n) {
  assert(dz != nullptr && logvar != nullptr && eps != nullptr && n >= 0);
#pragma omp parallel for schedule(static) if (run_parallel(n))
  for (int i = 0; i < n; ++i) {
    // z = mu + exp(0.5 logvar) * eps  =>  dmu += dz, dlogvar += dz * 0.5 exp(0.5 logvar) eps
    if (dmu != nullptr) dmu[i] += dz[i];
    if (dlogvar != nullptr) dlogvar[i] += dz[i] * 0.5f * std::exp(0.5f * logvar[i]) * eps[i];
  }
}

}  // namespace umf::nn
