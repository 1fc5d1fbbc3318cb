// Flow integration (Euler, RK4), classifier-free guidance and S-Flow's two paths.
#include <gtest/gtest.h>

#include <cmath>

#include "errors.h"
#include "umf/generator/flow/sflow_paths.h"
#include "umf/generator/flow/solver.h"
#include "umf/generator/nn/rng.h"

namespace umf::flow {
namespace {

// dx/dt = A x, A = [[-0.5, 2], [-2, -0.5]]: a damped rotation with the exact solution
// x(t) = e^{-t/2} [[cos 2t, sin 2t], [-sin 2t, cos 2t]] x(0).
void damped_rotation(const std::vector<float>& x, double, std::vector<float>& v) {
  v = {-0.5f * x[0] + 2 * x[1], -2 * x[0] - 0.5f * x[1]};
}

double error_at_one(Solver solver, int steps) {
  const std::vector<float> x = integrate({1.f, 0.f}, 0.0, 1.0, steps, solver, damped_rotation);
  const double decay = std::exp(-0.5), c = std::cos(2.0), s = std::sin(2.0);
  return std::hypot(x[0] - decay * c, x[1] - decay * -s);
}

TEST(FlowSolverTest, EulerAndRk4OnALinearField) {
  // one Euler step is x + h A x
  const std::vector<float> one = integrate({1.f, 0.f}, 0.0, 1.0, 1, Solver::kEuler, damped_rotation);
  EXPECT_FLOAT_EQ(one[0], 0.5f);
  EXPECT_FLOAT_EQ(one[1], -2.f);
  // RK4 is fourth order, Euler first: halving the step divides their errors by ~16 and ~2
  const double euler10 = error_at_one(Solver::kEuler, 10), euler20 = error_at_one(Solver::kEuler, 20);
  const double rk10 = error_at_one(Solver::kRk4, 10), rk20 = error_at_one(Solver::kRk4, 20);
  EXPECT_GT(euler10, 0.05);
  EXPECT_LT(rk10, 1e-4);
  EXPECT_NEAR(euler10 / euler20, 2.0, 0.3);
  EXPECT_NEAR(rk10 / rk20, 16.0, 3.0);
}

TEST(FlowSolverTest, TimeDependentFieldSeesTheRightTimes) {
  // dx/dt = 2 t on [0.2, 1]: x(1) = x(0) + 1 - 0.04; RK4 is exact for it, Euler sums left ends
  const VelocityField field = [](const std::vector<float>& x, double t, std::vector<float>& v) {
    v.assign(x.size(), static_cast<float>(2 * t));
  };
  EXPECT_NEAR(integrate({0.f}, 0.2, 1.0, 3, Solver::kRk4, field)[0], 0.96, 1e-6);
  const double h = 0.8 / 4;
  double euler = 0;
  for (int i = 0; i < 4; ++i) euler += h * 2 * (0.2 + i * h);
  EXPECT_NEAR(integrate({0.f}, 0.2, 1.0, 4, Solver::kEuler, field)[0], euler, 1e-6);
}

TEST(FlowSolverTest, GuidanceMixesConditionalAndUnconditional) {
  const std::vector<float> c = {1.f, -2.f, 0.5f}, u = {0.f, 1.f, 0.5f};
  std::vector<float> v;
  guided_velocity(c, u, 1.f, v);
  EXPECT_EQ(v, c);  // w = 1 is the conditional velocity
  guided_velocity(c, u, 0.f, v);
  EXPECT_EQ(v, u);
  guided_velocity(c, u, 3.f, v);
  EXPECT_FLOAT_EQ(v[0], 3.f);
  EXPECT_FLOAT_EQ(v[1], 1.f - 9.f);
  EXPECT_FLOAT_EQ(v[2], 0.5f);
}

TEST(FlowSolverTest, SolverNames) {
  EXPECT_EQ(parse_solver("euler", "--solver"), Solver::kEuler);
  EXPECT_EQ(parse_solver("rk4", "--solver"), Solver::kRk4);
  EXPECT_STREQ(solver_name(Solver::kRk4), "rk4");
  EXPECT_EQ(test::error_of([] { parse_solver("heun", "--solver"); }),
            "--solver: unknown solver 'heun' (expected euler or rk4)");
}

TEST(SFlowPathsTest, BothPathsInputsAndTargets) {
  const int P = 3, R = 2;
  nn::Rng rng(3);
  std::vector<float> W(P * R), C(P * R), eps(P * R);
  for (auto* v : {&W, &C, &eps})
    for (float& x : *v) x = rng.normal();
  const double t = 0.25;
  const SFlowExample ex = sflow_example(W, C, C, eps, P, R, t);
  ASSERT_EQ(ex.input.size(), size_t(P) * 2 * R);
  const auto [x_r, x_a] = split_channels(ex.input, P, R);
  for (int i = 0; i < P * R; ++i) {
    EXPECT_FLOAT_EQ(x_r[i], t * C[i] + (1 - t) * eps[i]);  // noise -> context
    EXPECT_FLOAT_EQ(x_a[i], t * W[i] + (1 - t) * C[i]);    // context -> response
    EXPECT_FLOAT_EQ(ex.target_r[i], C[i] - eps[i]);
    EXPECT_FLOAT_EQ(ex.target_a[i], W[i] - C[i]);
  }
  // the channel layout: token p holds x_r's R channels, then x_a's
  EXPECT_FLOAT_EQ(ex.input[2 * R + R], x_a[R]);
  EXPECT_EQ(concat_channels(x_r, x_a, P, R), ex.input);

  // following the exact velocity from the sampler's start concat(eps, C) reaches concat(C, W)
  const std::vector<float> target = concat_channels(ex.target_r, ex.target_a, P, R);
  const VelocityField exact = [&](const std::vector<float>&, double, std::vector<float>& v) {
    v = target;
  };
  const std::vector<float> end =
      integrate(concat_channels(eps, C, P, R), 0.0, 1.0, 10, Solver::kEuler, exact);
  const auto [context, response] = split_channels(end, P, R);
  for (int i = 0; i < P * R; ++i) {
    EXPECT_NEAR(response[i], W[i], 1e-5);
    EXPECT_NEAR(context[i], C[i], 1e-5);
  }
}

// The reaction path's start: C itself without noise (and nothing drawn), else C + sigma eps_a
// with eps_a the stream's next normals.
TEST(SFlowPathsTest, TheReactionStartIsTheContextPlusScaledNoise) {
  const std::vector<float> C = {0.5f, -1.f, 2.f, 0.f};
  nn::Rng rng(7), same(7);
  EXPECT_EQ(reaction_start(C, 0.f, rng), C);
  EXPECT_EQ(rng.normal(), same.normal());  // sigma 0 took nothing from the stream
  nn::Rng a(9), b(9);
  const std::vector<float> S = reaction_start(C, 0.5f, a);
  const std::vector<float> eps_a = nn::normals(C.size(), b);
  for (size_t i = 0; i < C.size(); ++i) EXPECT_FLOAT_EQ(S[i], C[i] + 0.5f * eps_a[i]);
}

// S-Flow's training times: exponent 1 is the uniform draw itself (the paper's, and the stream as
// before the option); exponent k is u^k, of mean 1 / (k + 1), P(t < 0.05) = 0.05^(1/k).
TEST(SFlowPathsTest, TrainingTimesAreAPowerOfAUniformDraw) {
  nn::Rng rng(3), same(3);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(sflow_time(rng, 1.f), same.uniform());
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(sflow_time(rng, 2.f), std::pow(same.uniform(), 2));
  const int n = 20000;
  double sum = 0, early = 0;
  for (int i = 0; i < n; ++i) {
    const double t = sflow_time(rng, 2.f);
    ASSERT_TRUE(t >= 0 && t <= 1) << t;
    sum += t;
    early += t < 0.05;
  }
  EXPECT_NEAR(sum / n, 1.0 / 3, 0.01);
  EXPECT_NEAR(early / n, std::sqrt(0.05), 0.01);
}

// With the start noise (FlowConfig::response_start_noise) the reaction path runs from the start
// S = C + sigma eps_a given; the context path is as before.
TEST(SFlowPathsTest, TheReactionPathFromANoisyStart) {
  const int P = 2, R = 3;
  nn::Rng rng(4);
  std::vector<float> W(P * R), C(P * R), S(P * R), eps(P * R);
  for (auto* v : {&W, &C, &S, &eps})
    for (float& x : *v) x = rng.normal();
  const double t = 0.6;
  const SFlowExample ex = sflow_example(W, C, S, eps, P, R, t);
  const auto [x_r, x_a] = split_channels(ex.input, P, R);
  for (int i = 0; i < P * R; ++i) {
    EXPECT_FLOAT_EQ(x_r[i], t * C[i] + (1 - t) * eps[i]);
    EXPECT_FLOAT_EQ(x_a[i], t * W[i] + (1 - t) * S[i]);
    EXPECT_FLOAT_EQ(ex.target_r[i], C[i] - eps[i]);
    EXPECT_FLOAT_EQ(ex.target_a[i], W[i] - S[i]);
  }
}

}  // namespace
}  // namespace umf::flow
