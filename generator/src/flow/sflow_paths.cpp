// S-Flow's two paths (sflow_paths.h).
#include "umf/generator/flow/sflow_paths.h"

#include "umf/generator/nn/ops.h"

#include <cassert>
#include <cmath>

namespace umf::flow {

double sflow_time(nn::Rng& rng, float exponent) {
  const double u = rng.uniform();
  return exponent == 1.f ? u : std::pow(u, static_cast<double>(exponent));
}

std::vector<float> concat_channels(const std::vector<float>& a, const std::vector<float>& b, int P,
                                   int R) {
  assert(a.size() == static_cast<size_t>(P) * R && b.size() == a.size());
  std::vector<float> out(static_cast<size_t>(P) * 2 * R);
  nn::concat_channels_forward(out.data(), a.data(), b.data(), P, R, R);
  return out;
}

ChannelHalves split_channels(const std::vector<float>& x, int P, int R) {
  assert(x.size() == static_cast<size_t>(P) * 2 * R);
  ChannelHalves h{std::vector<float>(static_cast<size_t>(P) * R),
                  std::vector<float>(static_cast<size_t>(P) * R)};
  nn::split_channels_forward(h.first.data(), h.second.data(), x.data(), P, R, R);
  return h;
}

std::vector<float> with_context(const std::vector<float>& x, const std::vector<float>& C, int P,
                                int R) {
  assert(x.size() == static_cast<size_t>(P) * 2 * R && C.size() == static_cast<size_t>(P) * R);
  std::vector<float> out(static_cast<size_t>(P) * 3 * R);
  nn::concat_channels_forward(out.data(), x.data(), C.data(), P, 2 * R, R);
  return out;
}

ChannelHalves split_context(const std::vector<float>& dx, int P, int R) {
  assert(dx.size() == static_cast<size_t>(P) * 3 * R);
  ChannelHalves h{std::vector<float>(static_cast<size_t>(P) * 2 * R),
                  std::vector<float>(static_cast<size_t>(P) * R)};
  nn::split_channels_forward(h.first.data(), h.second.data(), dx.data(), P, 2 * R, R);
  return h;
}

std::vector<float> reaction_start(const std::vector<float>& C, float sigma, nn::Rng& rng) {
  std::vector<float> start = C;
  if (sigma > 0) {
    const std::vector<float> eps_a = nn::normals(C.size(), rng);
    for (size_t i = 0; i < start.size(); ++i) start[i] += sigma * eps_a[i];
  }
  return start;
}

SFlowExample sflow_example(const std::vector<float>& W, const std::vector<float>& C,
                           const std::vector<float>& start, const std::vector<float>& eps, int P,
                           int R, double t) {
  const size_t n = static_cast<size_t>(P) * R;
  assert(W.size() == n && C.size() == n && start.size() == n && eps.size() == n);
  const float tf = static_cast<float>(t);
  std::vector<float> x_r(n), x_a(n);
  SFlowExample ex;
  ex.target_r.resize(n);
  ex.target_a.resize(n);
  for (size_t i = 0; i < n; ++i) {
    x_r[i] = tf * C[i] + (1 - tf) * eps[i];
    x_a[i] = tf * W[i] + (1 - tf) * start[i];
    ex.target_r[i] = C[i] - eps[i];
    ex.target_a[i] = W[i] - start[i];
  }
  ex.input = concat_channels(x_r, x_a, P, R);
  ex.t = t;
  return ex;
}

}  // namespace umf::flow
