// P-Flow's token pyramid (pyramid.h).
#include "umf/generator/flow/pyramid.h"

#include <cassert>
#include <cmath>
#include <string>

#include "umf/generator/nn/ops.h"
#include "umf/motion/error.h"

namespace umf::flow {

std::vector<float> grid_down(const std::vector<float>& x, int side, int R) {
  assert(side % 2 == 0 && x.size() == static_cast<size_t>(side) * side * R);
  std::vector<float> out(static_cast<size_t>(side / 2) * (side / 2) * R);
  nn::avg_pool2x2_forward(out.data(), x.data(), 1, side, R);
  return out;
}

std::vector<float> grid_up(const std::vector<float>& x, int side, int R) {
  assert(x.size() == static_cast<size_t>(side) * side * R);
  std::vector<float> out(static_cast<size_t>(2 * side) * (2 * side) * R);
  nn::upsample_nearest2x_forward(out.data(), x.data(), 1, 2 * side, R);
  return out;
}

std::vector<float> grid_down_to(std::vector<float> x, int side, int to_side, int R) {
  assert(to_side >= 1 && side % to_side == 0);
  for (; side > to_side; side /= 2) x = grid_down(x, side, R);
  return x;
}

PyramidSchedule pyramid_schedule(int full_side, int stages) {
  if (stages < 1) fail("pyramid", "needs at least one stage, got " + std::to_string(stages));
  if (stages > 1 && (full_side % (1 << (stages - 1)) != 0))
    fail("pyramid", "a " + std::to_string(full_side) + " x " + std::to_string(full_side) +
                        " token grid cannot be halved " + std::to_string(stages - 1) + " times");
  PyramidSchedule s;
  s.full_side = full_side;
  s.start.resize(stages);
  s.end.resize(stages);
  for (int k = 0; k < stages; ++k) s.start[k] = static_cast<double>(k) / stages;
  for (int k = 1; k < stages; ++k) s.end[k - 1] = 2 * s.start[k] / (1 + s.start[k]);
  s.end[stages - 1] = 1.0;
  return s;
}

std::vector<float> down_to_stage(const std::vector<float>& z, const PyramidSchedule& s, int R,
                                 int k) {
  return grid_down_to(z, s.full_side, s.side(k), R);
}

StageExample pyramid_example(const std::vector<float>& z, const std::vector<float>& noise,
                             const PyramidSchedule& s, int R, int k, double t_prime) {
  assert(k >= 0 && k < s.stages());
  const size_t n = static_cast<size_t>(s.side(k)) * s.side(k) * R;
  assert(noise.size() == n);
  const std::vector<float> z_k = down_to_stage(z, s, R, k);
  const float e = static_cast<float>(s.end[k]), b = static_cast<float>(s.start[k]);
  StageExample ex;
  ex.end.resize(n);
  ex.start = noise;
  std::vector<float> coarse;  // Up(Down_{k-1}(z)) at stage k's side
  if (k > 0) coarse = grid_up(down_to_stage(z, s, R, k - 1), s.side(k - 1), R);
  for (size_t i = 0; i < n; ++i) {
    ex.end[i] = e * z_k[i] + (1 - e) * noise[i];
    if (k > 0) ex.start[i] = b * coarse[i] + (1 - b) * noise[i];
  }
  const float tp = static_cast<float>(t_prime);
  ex.x.resize(n);
  ex.target.resize(n);
  for (size_t i = 0; i < n; ++i) {
    ex.x[i] = tp * ex.end[i] + (1 - tp) * ex.start[i];
    ex.target[i] = ex.end[i] - ex.start[i];
  }
  ex.t = s.start[k] + t_prime * (s.end[k] - s.start[k]);
  return ex;
}

std::vector<float> pyramid_jump(const std::vector<float>& x, const PyramidSchedule& s, int R,
                                int k, nn::Rng& rng) {
  assert(k >= 1 && k < s.stages());
  const int side = s.side(k);
  std::vector<float> out = grid_up(x, s.side(k - 1), R);
  const float scale = static_cast<float>(s.start[k] / s.end[k - 1]);
  const float alpha = static_cast<float>(std::sqrt(3.0) * (1 - s.start[k]) / 2);
  // N(0, Sigma) with Sigma = 1 on the diagonal and -1/3 off it is sqrt(4/3) (g - mean g) for
  // g ~ N(0, I_4): Sigma = (4/3)(I - 11^T / 4), the block mean removed
  const float spread = static_cast<float>(std::sqrt(4.0 / 3.0));
  for (size_t i = 0; i < out.size(); ++i) out[i] *= scale;
  for (int row = 0; row < side; row += 2)
    for (int col = 0; col < side; col += 2)
      for (int c = 0; c < R; ++c) {
        float g[4], mean = 0;
        for (float& v : g) mean += (v = rng.normal()) / 4;
        for (int q = 0; q < 4; ++q) {
          const size_t token = static_cast<size_t>(row + q / 2) * side + col + q % 2;
          out[token * R + c] += alpha * spread * (g[q] - mean);
        }
      }
  return out;
}

}  // namespace umf::flow
