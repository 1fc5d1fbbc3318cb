// Losses: masked MSE, masked SmoothL1 (torch.nn.SmoothL1Loss), and the VAE's KL term.
// Forward returns the loss (double accumulation, rows in order); backward adds dloss * dL/dinp.
//
// Dimensions: N = rows (frames or tokens), C = channels, B = batch, D = dims per sample.
#include <cassert>
#include <cmath>

#include "nn/ops_internal.h"
#include "umf/generator/nn/ops.h"

namespace umf::nn {

using internal::at;

namespace {

// sum_n w_n, w_n = 1 when row_weight is nullptr
double weight_sum(const float* row_weight, int N) {
  if (row_weight == nullptr) return static_cast<double>(N);
  double sum = 0.0;
  for (int n = 0; n < N; ++n) sum += row_weight[n];
  return sum;
}

// L = sum_n w_n sum_c l(x - y) / (C sum_n w_n) for an elementwise l
template <typename Elementwise>
float masked_mean_forward(const float* inp, const float* target, const float* row_weight, int N,
                          int C, Elementwise l) {
  assert(inp != nullptr && target != nullptr && N > 0 && C > 0);
  const double total_weight = weight_sum(row_weight, N);
  assert(total_weight > 0.0);
  double sum = 0.0;
  for (int n = 0; n < N; ++n) {
    const double w = row_weight != nullptr ? row_weight[n] : 1.0;
    if (w == 0.0) continue;
    const float* x = inp + at(n, C);
    const float* y = target + at(n, C);
    double row = 0.0;
    for (int c = 0; c < C; ++c) row += l(static_cast<double>(x[c]) - y[c]);
    sum += w * row;
  }
  return static_cast<float>(sum / (total_weight * C));
}

// dinp += dloss * w_n l'(x - y) / (C sum w), dtarget -= the same
template <typename Derivative>
void masked_mean_backward(float* dinp, float* dtarget, const float* inp, const float* target,
                          const float* row_weight, int N, int C, float dloss, Derivative dl) {
  assert(inp != nullptr && target != nullptr && N > 0 && C > 0);
  const double total_weight = weight_sum(row_weight, N);
  assert(total_weight > 0.0);
  const double norm = static_cast<double>(dloss) / (total_weight * C);
#pragma omp parallel for schedule(static) if (static_cast<long>(N) * C >= internal::kParallelMinElements)
  for (int n = 0; n < N; ++n) {
    const double w = row_weight != nullptr ? row_weight[n] : 1.0;
    if (w == 0.0) continue;
    const float* x = inp + at(n, C);
    const float* y = target + at(n, C);
    for (int c = 0; c < C; ++c) {
      const float g = static_cast<float>(norm * w * dl(static_cast<double>(x[c]) - y[c]));
      if (dinp != nullptr) dinp[at(n, C) + c] += g;
      if (dtarget != nullptr) dtarget[at(n, C) + c] -= g;
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// MSE

float mse_forward(const float* inp, const float* target, const float* row_weight, int N, int C) {
  return masked_mean_forward(inp, target, row_weight, N, C, [](double d) { return d * d; });
}

void mse_backward(float* dinp, float* dtarget, const float* inp, const float* target,
                  const float* row_weight, int N, int C, float dloss) {
  // l = d^2  =>  l' = 2 d
  masked_mean_backward(dinp, dtarget, inp, target, row_weight, N, C, dloss,
                       [](double d) { return 2.0 * d; });
}

// ---------------------------------------------------------------------------------------------
// SmoothL1

float smooth_l1_forward(const float* inp, const float* target, const float* row_weight, int N,
                        int C, float beta) {
  assert(beta > 0.f);
  const double bt = beta;
  return masked_mean_forward(inp, target, row_weight, N, C, [bt](double d) {
    const double a = std::fabs(d);
    return a < bt ? 0.5 * d * d / bt : a - 0.5 * bt;
  });
}

void smooth_l1_backward(float* dinp, float* dtarget, const float* inp, const float* target,
                        const float* row_weight, int N, int C, float dloss, float beta) {
  assert(beta > 0.f);
  const double bt = beta;
  // l = 0.5 d^2 / beta if |d| < beta else |d| - 0.5 beta  =>  l' = d / beta or sign(d)
  masked_mean_backward(dinp, dtarget, inp, target, row_weight, N, C, dloss, [bt](double d) {
    if (std::fabs(d) < bt) return d / bt;
    return d > 0.0 ? 1.0 : -1.0;
  });
}

// ---------------------------------------------------------------------------------------------
// KL(N(mu, exp(logvar)) || N(0, I))

float kl_forward(const float* mu, const float* logvar, int B, int D) {
  assert(mu != nullptr && logvar != nullptr && B > 0 && D > 0);
  double sum = 0.0;
  const long n = static_cast<long>(B) * D;
  for (long i = 0; i < n; ++i) {
    const double m = mu[i], lv = logvar[i];
    sum += -0.5 * (1.0 + lv - m * m - std::exp(lv));
  }
  return static_cast<float>(sum / B);
}

void kl_backward(float* dmu, float* dlogvar, const float* mu, const float* logvar, int B, int D,
                 float dloss) {
  assert(mu != nullptr && logvar != nullptr && B > 0 && D > 0);
  const long n = static_cast<long>(B) * D;
  const double norm = static_cast<double>(dloss) / B;
  // L = (1/B) sum -0.5 (1 + logvar - mu^2 - exp(logvar))  =>
  // dmu += mu / B, dlogvar += 0.5 (exp(logvar) - 1) / B
#pragma omp parallel for schedule(static) if (n >= internal::kParallelMinElements)
  for (long i = 0; i < n; ++i) {
    if (dmu != nullptr) dmu[i] += static_cast<float>(norm * mu[i]);
    if (dlogvar != nullptr) {
      dlogvar[i] += static_cast<float>(norm * 0.5 * (std::exp(static_cast<double>(logvar[i])) - 1.0));
    }
  }
}

}  // namespace umf::nn
