// A small finite-difference gradient checker for the hand-written backward passes.
//
// Usage: make a scalar loss of the op's outputs (weighted_sum() with random weights is the usual
// choice: its gradient w.r.t. the outputs is the weights), run backward once to get the analytic
// gradient of one input buffer, then
//   GradCheckResult r = grad_check(x, dx, n, [&] { forward...; return weighted_sum(...); });
//   EXPECT_LE(r.max_rel_error, 1e-3) << r;
// grad_check perturbs x[i] in place (x[i] + h and x[i] - h), calls loss() and restores x[i]
// exactly; loss() must read x and recompute everything it depends on (also caches).
//
// Numeric gradient: the central difference D(h) = (L(x+h) - L(x-h)) / (2h), dividing by the step
// actually taken after float rounding, with Richardson extrapolation (4 D(h) - D(2h)) / 3, whose
// error is O(h^4): so the step can be large (h = rel_step * max(|x|, 1), 1e-2 by default), which
// keeps float32 rounding in the forward pass (about 1e-7 * |loss| per evaluation, divided by h)
// small next to the gradient.
//
// Error measure, per element: |analytic - numeric| / max(|analytic|, |numeric|, floor), with
// floor = max(abs_floor, rel_floor * max_i |analytic_i|): elements whose gradient is tiny next
// to the buffer's largest are judged on the buffer's scale rather than their own.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <ostream>
#include <vector>

#include "umf/generator/nn/rng.h"

namespace umf::test {

struct GradCheckOptions {
  double rel_step = 1e-2;    // h = rel_step * max(|x_i|, 1)
  bool richardson = true;    // extrapolate D(h), D(2h); false: plain central difference D(h)
  double abs_floor = 1e-6;   // denominators never below this
  double rel_floor = 1e-2;   // nor below this fraction of the largest analytic entry
};

struct GradCheckResult {
  double max_rel_error = 0.0;  // the measure above, maximised over the buffer
  size_t worst_index = 0;      // where it was reached
  double analytic = 0.0;       // analytic and numeric gradient there
  double numeric = 0.0;
  size_t checked = 0;          // elements compared
};

inline std::ostream& operator<<(std::ostream& os, const GradCheckResult& r) {
  return os << "max rel error " << r.max_rel_error << " at [" << r.worst_index << "] (analytic "
            << r.analytic << ", numeric " << r.numeric << ", " << r.checked << " checked)";
}

// D(h) = (L(x_i + h) - L(x_i - h)) / (step actually taken after float rounding); restores x[i].
inline double central_difference(float* x, size_t i, double h,
                                 const std::function<double()>& loss) {
  const float x0 = x[i];
  const float x_plus = static_cast<float>(x0 + h);
  const float x_minus = static_cast<float>(x0 - h);
  x[i] = x_plus;
  const double loss_plus = loss();
  x[i] = x_minus;
  const double loss_minus = loss();
  x[i] = x0;
  return (loss_plus - loss_minus) / (double(x_plus) - double(x_minus));
}

// Compares analytic[i] with the central difference of loss() in x[i], for i < n.
inline GradCheckResult grad_check(float* x, const float* analytic, size_t n,
                                  const std::function<double()>& loss,
                                  const GradCheckOptions& options = {}) {
  GradCheckResult result;
  double max_analytic = 0.0;
  for (size_t i = 0; i < n; ++i) max_analytic = std::max(max_analytic, std::fabs(double(analytic[i])));
  const double floor = std::max(options.abs_floor, options.rel_floor * max_analytic);
  auto central = [&](size_t i, double h) { return central_difference(x, i, h, loss); };
  for (size_t i = 0; i < n; ++i) {
    const double h = options.rel_step * std::max(1.0, std::fabs(double(x[i])));
    const double numeric =
        options.richardson ? (4.0 * central(i, h) - central(i, 2.0 * h)) / 3.0 : central(i, h);
    const double a = analytic[i];
    const double denominator = std::max({std::fabs(a), std::fabs(numeric), floor});
    const double error = std::fabs(a - numeric) / denominator;
    if (error > result.max_rel_error || result.checked == 0) {
      result.max_rel_error = error;
      result.worst_index = i;
      result.analytic = a;
      result.numeric = numeric;
    }
    ++result.checked;
  }
  loss();  // leave the caller's buffers as computed from the unperturbed x
  return result;
}

// sum_i w_i * out_i in double: a scalar loss whose gradient w.r.t. out is w.
inline double weighted_sum(const float* out, const float* w, size_t n) {
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) sum += static_cast<double>(out[i]) * w[i];
  return sum;
}

// The relative error of a whole gradient as a vector, |analytic - numeric|_2 / |numeric|_2, with
// Richardson-extrapolated central differences at step h = rel_step * max(|x_i|, 1). Whole layers
// in float32 carry ~1e-6 of rounding noise per loss evaluation (dozens of LayerNorm outputs, each
// rounded), which the per-element measure of grad_check turns into percent-level errors on the
// smallest entries; blocks are therefore judged as vectors, single ops element by element.
inline double grad_check_norm(float* x, const float* analytic, size_t n,
                              const std::function<double()>& loss, double rel_step = 1e-2) {
  auto central = [&](size_t i, double h) { return central_difference(x, i, h, loss); };
  double diff2 = 0.0, norm2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double h = rel_step * std::max(1.0, std::fabs(double(x[i])));
    const double numeric = (4.0 * central(i, h) - central(i, 2.0 * h)) / 3.0;
    diff2 += (numeric - analytic[i]) * (numeric - analytic[i]);
    norm2 += numeric * numeric;
  }
  return std::sqrt(diff2) / std::max(std::sqrt(norm2), 1e-12);
}

// The gradient along one random unit direction d of the whole buffer: |analytic . d - D_d| where
// D_d = (L(x + h d) - L(x - h d)) / 2h, against the tolerance abs_tol + rel_tol |D_d|; returns
// the error divided by that tolerance (<= 1 passes). Two loss evaluations per buffer instead of
// four per element: for whole networks, where grad_check_norm would take minutes. A wrong
// gradient in any element shows up unless it happens to be orthogonal to d.
inline double grad_check_direction(float* x, const float* analytic, size_t n,
                                   const std::function<double()>& loss, uint64_t seed,
                                   double h = 1e-2, double abs_tol = 1e-3, double rel_tol = 2e-2) {
  nn::Rng rng(seed);
  std::vector<double> dir(n);
  double norm2 = 0.0;
  for (double& v : dir) {
    v = rng.normal();
    norm2 += v * v;
  }
  const std::vector<float> saved(x, x + n);
  double along = 0.0;
  for (size_t i = 0; i < n; ++i) {
    dir[i] /= std::sqrt(norm2);
    along += dir[i] * analytic[i];
  }
  const auto shifted = [&](double step) {
    for (size_t i = 0; i < n; ++i) x[i] = static_cast<float>(saved[i] + step * dir[i]);
    return loss();
  };
  const double numeric = (shifted(h) - shifted(-h)) / (2 * h);
  std::copy(saved.begin(), saved.end(), x);
  return std::fabs(along - numeric) / (abs_tol + rel_tol * std::fabs(numeric));
}

}  // namespace umf::test
