// Tests for params.cpp: the layout (offsets, alignment, padding), registration errors, zero_grad,
// and the initialisers (bounds, statistics, determinism).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/rng.h"
#include "umf/motion/error.h"
#include "errors.h"

namespace umf::nn {
namespace {

using ::testing::HasSubstr;

using test::error_of;

struct Moments {
  double mean = 0.0;
  double variance = 0.0;
  double max_abs = 0.0;
};

Moments moments(const float* x, int64_t n) {
  Moments m;
  for (int64_t i = 0; i < n; ++i) m.mean += x[i];
  m.mean /= static_cast<double>(n);
  for (int64_t i = 0; i < n; ++i) {
    m.variance += (x[i] - m.mean) * (x[i] - m.mean);
    m.max_abs = std::max(m.max_abs, std::abs(double{x[i]}));
  }
  m.variance /= static_cast<double>(n);
  return m;
}

// A store shaped like a small transformer block, with odd sizes so that padding appears.
ParamStore make_store() {
  ParamStore s;
  s.add("blk.norm.weight", {3}, Init::kOnes);
  s.add("blk.linear.weight", {4, 5}, Init::xavier_uniform());
  s.add("blk.scale", {}, Init::kOnes);
  s.add("blk.empty", {0, 7}, Init::kZeros);
  s.add("blk.conv.weight", {2, 3, 4}, Init::xavier_uniform());
  s.add("blk.embed", {6, 2}, Init::normal(0.02f), /*decay=*/false);
  return s;
}

// ---- layout ----

TEST(ParamsTest, LayoutIsAlignedContiguousAndInRegistrationOrder) {
  ParamStore s = make_store();
  EXPECT_FALSE(s.allocated());
  s.allocate();
  ASSERT_EQ(s.size(), 6);
  EXPECT_EQ(s.total_numel(), 3 + 20 + 1 + 0 + 24 + 12);
  const std::vector<int64_t> expected_offsets = {0, 16, 48, 64, 64, 96};
  for (int i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.offset(i), expected_offsets[i]) << s.name(i);
    EXPECT_EQ(s.offset(i) % ParamStore::kAlign, 0) << s.name(i);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(s.value(i)) % 64, 0u) << s.name(i);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(s.grad(i)) % 64, 0u) << s.name(i);
    EXPECT_EQ(s.value(i), s.values() + s.offset(i));
    EXPECT_EQ(s.grad(i), s.grads() + s.offset(i));
    if (i + 1 < s.size()) {
      EXPECT_LE(s.offset(i) + s.numel(i), s.offset(i + 1));
    }
  }
  EXPECT_EQ(s.buffer_numel(), 112);
  EXPECT_EQ(s.numel(2), 1);  // a scalar holds one value
  EXPECT_EQ(s.numel(3), 0);
  EXPECT_EQ(s.shape(4), (std::vector<int64_t>{2, 3, 4}));
  EXPECT_EQ(s.name(1), "blk.linear.weight");
  EXPECT_EQ(s.find("blk.conv.weight"), 4);
  EXPECT_EQ(s.find("blk.nope"), -1);
}

TEST(ParamsTest, DecayDefaultsToWeightsOnly) {
  ParamStore s = make_store();
  EXPECT_FALSE(s.decay(0));  // 1-D
  EXPECT_TRUE(s.decay(1));   // 2-D
  EXPECT_FALSE(s.decay(2));  // scalar
  EXPECT_TRUE(s.decay(4));   // 3-D
  EXPECT_FALSE(s.decay(5));  // 2-D, explicitly excluded (an embedding)
}

TEST(ParamsTest, BuffersStartZeroAndPaddingStaysZero) {
  ParamStore s = make_store();
  s.allocate();
  for (int64_t j = 0; j < s.buffer_numel(); ++j) {
    ASSERT_EQ(s.values()[j], 0.f);
    ASSERT_EQ(s.grads()[j], 0.f);
  }
  Rng rng(1);
  s.initialise(rng);
  // only the tensors' own ranges are written
  std::vector<bool> inside(static_cast<size_t>(s.buffer_numel()), false);
  for (int i = 0; i < s.size(); ++i)
    for (int64_t j = 0; j < s.numel(i); ++j) inside[static_cast<size_t>(s.offset(i) + j)] = true;
  for (int64_t j = 0; j < s.buffer_numel(); ++j)
    if (!inside[static_cast<size_t>(j)]) {
      EXPECT_EQ(s.values()[j], 0.f) << "padding float " << j;
    }
}

TEST(ParamsTest, ZeroGradClearsEveryGradient) {
  ParamStore s = make_store();
  s.allocate();
  for (int64_t j = 0; j < s.buffer_numel(); ++j) s.grads()[j] = 1.5f;
  s.zero_grad();
  for (int64_t j = 0; j < s.buffer_numel(); ++j) ASSERT_EQ(s.grads()[j], 0.f) << j;
}

TEST(ParamsTest, InferenceStoreHasNoGradients) {
  ParamStore s = make_store();
  s.allocate(/*with_grads=*/false);
  EXPECT_TRUE(s.allocated());
  EXPECT_FALSE(s.has_grads());
  EXPECT_EQ(s.grads(), nullptr);
  EXPECT_NE(s.values(), nullptr);
}

TEST(ParamsTest, EmptyStoreAllocates) {
  ParamStore s;
  s.allocate();
  EXPECT_EQ(s.size(), 0);
  EXPECT_EQ(s.buffer_numel(), 0);
  s.zero_grad();
  Rng rng(0);
  s.initialise(rng);
}

TEST(ParamsTest, ValueViewsCarryNamesShapesAndPointers) {
  ParamStore s = make_store();
  s.allocate();
  const std::vector<TensorView> views = s.value_views("model.");
  ASSERT_EQ(views.size(), 6u);
  EXPECT_EQ(views[1].name, "model.blk.linear.weight");
  EXPECT_EQ(views[1].shape, (std::vector<int64_t>{4, 5}));
  EXPECT_EQ(views[1].data, s.value(1));
  EXPECT_EQ(views[1].numel(), 20);
  const ParamStore& cs = s;
  EXPECT_EQ(cs.value_views()[4].name, "blk.conv.weight");
}

// ---- registration errors ----

TEST(ParamsTest, RegistrationErrors) {
  ParamStore s;
  s.add("a.weight", {2, 2}, Init::xavier_uniform());
  EXPECT_THAT(error_of([&] { s.add("a.weight", {3}, Init::kZeros); }),
              HasSubstr("duplicate tensor name 'a.weight'"));
  EXPECT_THAT(error_of([&] { s.add("", {3}, Init::kZeros); }), HasSubstr("empty name"));
  EXPECT_THAT(error_of([&] { s.add("b", {2, -1}, Init::kZeros); }),
              HasSubstr("tensor 'b': negative dimension in [2, -1]"));
  EXPECT_THAT(error_of([&] { s.add("bias", {4}, Init::xavier_uniform()); }),
              HasSubstr("Xavier initialisation needs at least 2 dimensions, got [4]"));
  EXPECT_EQ(s.size(), 1);  // failed registrations leave no trace
  s.allocate();
  EXPECT_THAT(error_of([&] { s.add("late", {1}, Init::kZeros); }),
              HasSubstr("tensor 'late' added after allocate()"));
  EXPECT_THAT(error_of([&] { s.allocate(); }), HasSubstr("allocate() called twice"));
}

// ---- initialisers ----

TEST(ParamsTest, FansFollowPyTorch) {
  const Fans linear = compute_fans({256, 512});  // (fan_out, fan_in)
  EXPECT_EQ(linear.fan_in, 512);
  EXPECT_EQ(linear.fan_out, 256);
  const Fans conv = compute_fans({8, 4, 3, 5});  // (out, in, kh, kw)
  EXPECT_EQ(conv.fan_in, 4 * 15);
  EXPECT_EQ(conv.fan_out, 8 * 15);
  EXPECT_FLOAT_EQ(xavier_uniform_bound({256, 512}), std::sqrt(6.f / 768.f));
  EXPECT_FLOAT_EQ(xavier_uniform_bound({8, 4, 3, 5}, 2.f), 2.f * std::sqrt(6.f / 180.f));
}

TEST(ParamsTest, XavierUniformBoundsAndStatistics) {
  ParamStore s;
  const int w = s.add("w", {256, 512}, Init::xavier_uniform());
  const int in_proj = s.add("attn.in_proj_weight", {3 * 64, 64}, Init::xavier_uniform());
  s.allocate();
  Rng rng(7);
  s.initialise(rng);
  for (int i : {w, in_proj}) {
    const float bound = xavier_uniform_bound(s.shape(i));
    const Moments m = moments(s.value(i), s.numel(i));
    EXPECT_LE(m.max_abs, bound) << s.name(i);
    EXPECT_GT(m.max_abs, 0.99 * bound) << s.name(i);  // the range is used up to the edge
    const double expected_variance = double{bound} * bound / 3.0;  // U(-b, b)
    EXPECT_NEAR(m.variance, expected_variance, 0.03 * expected_variance) << s.name(i);
    EXPECT_NEAR(m.mean, 0.0, 0.02 * bound) << s.name(i);
  }
  EXPECT_FLOAT_EQ(xavier_uniform_bound(s.shape(in_proj)), std::sqrt(6.f / 256.f));
}

TEST(ParamsTest, NormalUniformZerosOnes) {
  ParamStore s;
  const int normal = s.add("tok_emb", {1000, 64}, Init::normal(0.02f), false);
  const int uniform = s.add("u", {100, 100}, Init::uniform(0.5f));
  const int zeros = s.add("b", {33}, Init::kZeros);
  const int ones = s.add("ln.weight", {33}, Init::kOnes);
  s.allocate();
  for (int64_t j = 0; j < s.buffer_numel(); ++j) s.values()[j] = 9.f;  // initialise overwrites
  Rng rng(3);
  s.initialise(rng);

  const Moments n = moments(s.value(normal), s.numel(normal));
  EXPECT_NEAR(std::sqrt(n.variance), 0.02, 0.02 * 0.02);
  EXPECT_NEAR(n.mean, 0.0, 0.001);
  const Moments u = moments(s.value(uniform), s.numel(uniform));
  EXPECT_LE(u.max_abs, 0.5);
  EXPECT_NEAR(u.variance, 0.25 / 3.0, 0.03 * 0.25 / 3.0);
  for (int64_t j = 0; j < 33; ++j) {
    EXPECT_EQ(s.value(zeros)[j], 0.f);
    EXPECT_EQ(s.value(ones)[j], 1.f);
  }
}

TEST(ParamsTest, SameSeedSameWeightsDifferentSeedDifferent) {
  auto weights = [](uint64_t seed) {
    ParamStore s = make_store();
    s.allocate();
    Rng rng(seed);
    s.initialise(rng);
    return std::vector<float>(s.values(), s.values() + s.buffer_numel());
  };
  const std::vector<float> a = weights(42);
  EXPECT_EQ(a, weights(42));
  const std::vector<float> b = weights(43);
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (size_t j = 0; j < a.size(); ++j) differ += a[j] != b[j];
  EXPECT_GT(differ, 40);  // every random float differs (20 + 24 + 12 of them)
}

// initialise(rng, prefix) draws only the tensors under the prefix, and leaves the others alone.
TEST(ParamsTest, InitialiseUnderAPrefixLeavesTheRest) {
  ParamStore s;
  const int a = s.add("pflow.w", {4, 5}, Init::xavier_uniform());
  const int b = s.add("sflow.w", {4, 5}, Init::xavier_uniform());
  s.allocate();
  std::fill(s.value(a), s.value(a) + 20, 7.f);
  std::fill(s.value(b), s.value(b) + 20, 7.f);
  Rng rng(1);
  s.initialise(rng, "sflow.");
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(s.value(a)[k], 7.f);
    EXPECT_LT(std::fabs(s.value(b)[k]), 1.f);
  }
}

}  // namespace
}  // namespace umf::nn
