// S-Flow's two paths (sflow_paths.h).
#include "umf/generator/flow/sflow_paths.h"

#include <algorithm>
#include <cassert>

namespace umf::flow {

std::vector<float> concat_channels(const std::vector<float>& a, const std::vector<float>& b, int P,
                                   int R) {
  assert(a.size() == static_cast<size_t>(P) * R && b.size() == a.size());
  std::vector<float> out(static_cast<size_t>(P) * 2 * R);
  for (int p = 0; p < P; ++p) {
    std::copy_n(&a[static_cast<size_t>(p) * R], R, &out[static_cast<size_t>(p) * 2 * R]);
    std::copy_n(&b[static_cast<size_t>(p) * R], R, &out[static_cast<size_t>(p) * 2 * R + R]);
  }
  return out;
}

namespace {

std::vector<float> half(const std::vector<float>& x, int P, int R, int which) {
  assert(x.size() == static_cast<size_t>(P) * 2 * R);
  std::vector<float> out(static_cast<size_t>(P) * R);
  for (int p = 0; p < P; ++p)
    std::copy_n(&x[static_cast<size_t>(p) * 2 * R + which * R], R, &out[static_cast<size_t>(p) * R]);
  return out;
}

}  // namespace

std::vector<float> first_half(const std::vector<float>& x, int P, int R) { return half(x, P, R, 0); }
std::vector<float> second_half(const std::vector<float>& x, int P, int R) {
  return half(x, P, R, 1);
}

SFlowExample sflow_example(const std::vector<float>& W, const std::vector<float>& C,
                           const std::vector<float>& eps, int P, int R, double t) {
  const size_t n = static_cast<size_t>(P) * R;
  assert(W.size() == n && C.size() == n && eps.size() == n);
  const float tf = static_cast<float>(t);
  std::vector<float> x_r(n), x_a(n);
  SFlowExample ex;
  ex.target_r.resize(n);
  ex.target_a.resize(n);
  for (size_t i = 0; i < n; ++i) {
    x_r[i] = tf * C[i] + (1 - tf) * eps[i];
    x_a[i] = tf * W[i] + (1 - tf) * C[i];
    ex.target_r[i] = C[i] - eps[i];
    ex.target_a[i] = W[i] - C[i];
  }
  ex.input = concat_channels(x_r, x_a, P, R);
  ex.t = t;
  return ex;
}

}  // namespace umf::flow
