// P-Flow's token pyramid: Down / Up on the grid, the stage times, the training endpoints against
// their formulas, and the jump-point re-noising checked statistically.
#include <gtest/gtest.h>

#include <cmath>

#include "errors.h"
#include "umf/generator/flow/pyramid.h"

namespace umf::flow {
namespace {

// A (side^2, R) latent whose value names its token and channel: 10 * token + channel.
std::vector<float> numbered(int side, int R) {
  std::vector<float> x(static_cast<size_t>(side) * side * R);
  for (size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(10 * (i / R) + i % R);
  return x;
}

TEST(PyramidTest, DownAveragesBlocksAndUpCopiesThem) {
  const std::vector<float> x = numbered(4, 2);  // tokens 0..15 on a 4 x 4 grid
  const std::vector<float> d = grid_down(x, 4, 2);
  ASSERT_EQ(d.size(), 4u * 2);
  // block (0, 0) = tokens 0, 1, 4, 5; block (1, 1) = tokens 10, 11, 14, 15
  EXPECT_FLOAT_EQ(d[0], 10 * (0 + 1 + 4 + 5) / 4.f);
  EXPECT_FLOAT_EQ(d[1], 10 * (0 + 1 + 4 + 5) / 4.f + 1);
  EXPECT_FLOAT_EQ(d[3 * 2], 10 * (10 + 11 + 14 + 15) / 4.f);
  const std::vector<float> u = grid_up(d, 2, 2);
  ASSERT_EQ(u.size(), x.size());
  for (int token : {0, 1, 4, 5}) EXPECT_FLOAT_EQ(u[token * 2], d[0]);
  for (int token : {10, 11, 14, 15}) EXPECT_FLOAT_EQ(u[token * 2 + 1], d[3 * 2 + 1]);
  EXPECT_EQ(grid_down(u, 4, 2), d);  // Down(Up(y)) = y
}

TEST(PyramidTest, ScheduleJoinsTheStages) {
  const PyramidSchedule two = pyramid_schedule(4, 2);
  EXPECT_EQ(two.side(0), 2);
  EXPECT_EQ(two.side(1), 4);
  EXPECT_DOUBLE_EQ(two.start[0], 0.0);
  EXPECT_DOUBLE_EQ(two.start[1], 0.5);
  EXPECT_DOUBLE_EQ(two.end[0], 2 * 0.5 / 1.5);
  EXPECT_DOUBLE_EQ(two.end[1], 1.0);
  const PyramidSchedule three = pyramid_schedule(4, 3);
  EXPECT_EQ(three.side(0), 1);
  for (int k = 1; k < 3; ++k) {
    EXPECT_GT(three.end[k - 1], three.start[k]);  // stages overlap in time: the jump adds noise
    EXPECT_DOUBLE_EQ(three.end[k - 1], 2 * three.start[k] / (1 + three.start[k]));
  }
  const PyramidSchedule one = pyramid_schedule(4, 1);
  EXPECT_EQ(one.side(0), 4);
  EXPECT_DOUBLE_EQ(one.end[0], 1.0);
  EXPECT_EQ(test::error_of([] { pyramid_schedule(4, 4); }),
            "pyramid: a 4 x 4 token grid cannot be halved 3 times");
  EXPECT_EQ(test::error_of([] { pyramid_schedule(4, 0); }),
            "pyramid: needs at least one stage, got 0");
}

TEST(PyramidTest, TrainingEndpointsFollowTheirFormulas) {
  const int R = 3;
  const PyramidSchedule s = pyramid_schedule(4, 2);
  nn::Rng rng(1);
  std::vector<float> z(16 * R);
  for (float& v : z) v = rng.normal();
  for (int k = 0; k < 2; ++k) {
    const int side = s.side(k);
    std::vector<float> noise(static_cast<size_t>(side) * side * R);
    for (float& v : noise) v = rng.normal();
    const double t_prime = 0.3;
    const StageExample ex = pyramid_example(z, noise, s, R, k, t_prime);
    const std::vector<float> z_k = k == 0 ? grid_down(z, 4, R) : z;
    const std::vector<float> coarse = grid_up(grid_down(z, 4, R), 2, R);
    for (size_t i = 0; i < noise.size(); ++i) {
      const double e = s.end[k], b = s.start[k];
      const double end = e * z_k[i] + (1 - e) * noise[i];
      const double start = k == 0 ? noise[i] : b * coarse[i] + (1 - b) * noise[i];
      EXPECT_NEAR(ex.end[i], end, 1e-6);
      EXPECT_NEAR(ex.start[i], start, 1e-6);
      EXPECT_NEAR(ex.x[i], t_prime * end + (1 - t_prime) * start, 1e-6);
      EXPECT_NEAR(ex.target[i], end - start, 1e-6);
    }
    EXPECT_DOUBLE_EQ(ex.t, s.start[k] + t_prime * (s.end[k] - s.start[k]));
  }
}

// Over many stage-(k-1) end points of one fixed latent, the re-noised latent has mean
// s_k Up(Down z) and, inside every 2 x 2 block, covariance (1 - s_k)^2 I: stage k's start.
void check_jump(int stages, int k) {
  const int R = 2, samples = 40000;
  const PyramidSchedule s = pyramid_schedule(4, stages);
  nn::Rng rng(7);
  std::vector<float> z(16 * R);
  for (float& v : z) v = rng.normal();
  const int side = s.side(k), prev = s.side(k - 1);
  const size_t n = static_cast<size_t>(side) * side * R;
  const std::vector<float> signal = grid_up(down_to_stage(z, s, R, k - 1), prev, R);
  std::vector<double> mean(n, 0.0), cov(n * n, 0.0);
  std::vector<float> noise(static_cast<size_t>(prev) * prev * R);
  for (int i = 0; i < samples; ++i) {
    for (float& v : noise) v = rng.normal();
    const StageExample ended = pyramid_example(z, noise, s, R, k - 1, 1.0);
    const std::vector<float> x = pyramid_jump(ended.x, s, R, k, rng);
    for (size_t a = 0; a < n; ++a) {
      const double da = x[a] - s.start[k] * signal[a];
      mean[a] += da / samples;
      for (size_t b = 0; b < n; ++b) cov[a * n + b] += da * (x[b] - s.start[k] * signal[b]) / samples;
    }
  }
  const double sigma = 1 - s.start[k];
  for (size_t a = 0; a < n; ++a) EXPECT_NEAR(mean[a], 0.0, 5 * sigma / std::sqrt(samples)) << a;
  const auto block = [&](size_t i) {
    const size_t token = i / R, row = token / side, col = token % side;
    return (row / 2) * side + col / 2 + 1000 * (i % R);  // block and channel
  };
  for (size_t a = 0; a < n; ++a)
    for (size_t b = 0; b < n; ++b) {
      if (block(a) != block(b)) continue;
      const double expected = a == b ? sigma * sigma : 0.0;
      EXPECT_NEAR(cov[a * n + b], expected, 0.03 * sigma * sigma) << a << ", " << b;
    }
}

TEST(PyramidTest, JumpRenoisingMatchesTheNextStagesStart) {
  check_jump(2, 1);
  check_jump(3, 1);
  check_jump(3, 2);
}

TEST(PyramidTest, JumpIsDeterministicForASeed) {
  const PyramidSchedule s = pyramid_schedule(4, 2);
  const std::vector<float> x = numbered(2, 3);
  nn::Rng a(5), b(5);
  EXPECT_EQ(pyramid_jump(x, s, 3, 1, a), pyramid_jump(x, s, 3, 1, b));
}

}  // namespace
}  // namespace umf::flow
