// Tests for optim.cpp: AdamW against hand-computed steps and on a quadratic, gradient clipping,
// the cosine schedule, the EMA, and training-state files resuming bit for bit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "test_paths.h"
#include "umf/generator/nn/optim.h"
#include "umf/generator/nn/rng.h"
#include "umf/generator/nn/safetensors.h"
#include "umf/motion/error.h"
#include "errors.h"

namespace umf::nn {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

using test::error_of;

std::vector<float> copy_of(const float* x, int64_t n) { return std::vector<float>(x, x + n); }

// One AdamW step for one element, in double, written straight from the PyTorch docs.
struct RefAdam {
  double p, m = 0, v = 0;
  void step(double g, int t, double lr, double b1, double b2, double eps, double wd) {
    p -= lr * wd * p;
    m = b1 * m + (1 - b1) * g;
    v = b2 * v + (1 - b2) * g * g;
    const double m_hat = m / (1 - std::pow(b1, t));
    const double v_hat = v / (1 - std::pow(b2, t));
    p -= lr * m_hat / (std::sqrt(v_hat) + eps);
  }
};

// A store with a weight (decays) and a bias (does not).
ParamStore make_store() {
  ParamStore s;
  s.add("layer.weight", {2, 3}, Init::uniform(1.f));
  s.add("layer.bias", {3}, Init::uniform(1.f));
  s.allocate();
  return s;
}

// The gradient of sum_j (p_j - target_j)^2 with target_j = 0.1 * j - 0.3 (over the buffer).
void quadratic_grad(ParamStore& s) {
  s.zero_grad();
  for (int i = 0; i < s.size(); ++i)
    for (int64_t j = 0; j < s.numel(i); ++j)
      s.grad(i)[j] = 2.f * (s.value(i)[j] - (0.1f * static_cast<float>(j) - 0.3f));
}

// ---- AdamW ----

TEST(OptimTest, AdamWDefaultsArePyTorchs) {
  const AdamWConfig c;
  EXPECT_EQ(c.lr, 1e-4f);
  EXPECT_EQ(c.beta1, 0.9f);
  EXPECT_EQ(c.beta2, 0.999f);
  EXPECT_EQ(c.eps, 1e-8f);
  EXPECT_EQ(c.weight_decay, 0.f);
}

TEST(OptimTest, AdamWStepsMatchHandComputedValues) {
  ParamStore s = make_store();
  const float p0[2][3] = {{0.5f, -1.f, 2.f}, {0.25f, 0.f, -0.75f}};
  const float g1[2][3] = {{0.1f, -0.2f, 0.3f}, {-1.f, 0.5f, 2e-3f}};
  const float g2[2][3] = {{-0.05f, 0.4f, 0.3f}, {0.2f, -0.5f, 1.f}};
  const AdamWConfig config{.lr = 0.01f, .beta1 = 0.9f, .beta2 = 0.999f, .eps = 1e-8f,
                           .weight_decay = 0.1f};
  AdamW adam(s, config);
  std::vector<RefAdam> ref;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) {
      s.value(i)[j] = p0[i][j];
      ref.push_back({p0[i][j]});
    }

  for (int t = 1; t <= 2; ++t) {
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 3; ++j) s.grad(i)[j] = (t == 1 ? g1 : g2)[i][j];
    adam.step(s);
    EXPECT_EQ(adam.step_count(), t);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 3; ++j) {
        const double wd = i == 0 ? 0.1 : 0.0;  // the bias does not decay
        RefAdam& r = ref[static_cast<size_t>(3 * i + j)];
        r.step((t == 1 ? g1 : g2)[i][j], t, 0.01, 0.9f, 0.999f, 1e-8f, wd);
        EXPECT_NEAR(s.value(i)[j], r.p, 1e-6) << "step " << t << " tensor " << i << " j " << j;
        EXPECT_NEAR(adam.m(s, i)[j], r.m, 1e-7);
        EXPECT_NEAR(adam.v(s, i)[j], r.v, 1e-9);
      }
  }
  // step 1 by hand: bias correction makes m_hat = g and v_hat = g^2, so the update is
  // lr * sign(g) (less eps); the weight also shrinks by lr * wd = 0.1 %
  RefAdam one{0.5};
  one.step(0.1, 1, 0.01, 0.9f, 0.999f, 1e-8f, 0.1);
  EXPECT_NEAR(one.p, 0.5 * (1 - 0.001) - 0.01, 1e-9);
}

TEST(OptimTest, WeightDecayIsDecoupledAndSkipsNoDecayTensors) {
  ParamStore s = make_store();
  for (int i = 0; i < 2; ++i)
    for (int64_t j = 0; j < s.numel(i); ++j) s.value(i)[j] = 1.f;
  AdamW adam(s, {.lr = 0.1f, .weight_decay = 0.5f});
  s.zero_grad();  // zero gradient: only the decay moves anything
  adam.step(s);
  for (int64_t j = 0; j < 6; ++j) EXPECT_FLOAT_EQ(s.value(0)[j], 0.95f);
  for (int64_t j = 0; j < 3; ++j) EXPECT_EQ(s.value(1)[j], 1.f);
}

TEST(OptimTest, AdamWMinimisesAQuadratic) {
  ParamStore s = make_store();
  Rng rng(5);
  s.initialise(rng);
  AdamW adam(s, {.lr = 0.02f});
  for (int it = 0; it < 1500; ++it) {
    quadratic_grad(s);
    adam.step(s);
  }
  for (int i = 0; i < s.size(); ++i)
    for (int64_t j = 0; j < s.numel(i); ++j)
      EXPECT_NEAR(s.value(i)[j], 0.1f * static_cast<float>(j) - 0.3f, 2e-3) << s.name(i) << j;
}

TEST(OptimTest, AdamWStateJsonRoundTrip) {
  ParamStore s = make_store();
  AdamW a(s, {.lr = 3e-4f, .beta1 = 0.8f, .beta2 = 0.95f, .eps = 1e-6f, .weight_decay = 0.01f});
  s.zero_grad();
  a.step(s);
  a.step(s);
  AdamW b(s);
  b.restore_state_json(nlohmann::json::parse(a.state_json().dump()), "state");
  EXPECT_EQ(b.step_count(), 2);
  EXPECT_EQ(b.config().lr, 3e-4f);
  EXPECT_EQ(b.config().beta1, 0.8f);
  EXPECT_EQ(b.config().beta2, 0.95f);
  EXPECT_EQ(b.config().eps, 1e-6f);
  EXPECT_EQ(b.config().weight_decay, 0.01f);
  EXPECT_THAT(error_of([&] { b.restore_state_json({{"step", 1}}, "ckpt.safetensors"); }),
              AllOf(HasSubstr("ckpt.safetensors"), HasSubstr("has no 'lr'")));
  EXPECT_THAT(error_of([&] { b.restore_state_json({{"step", -1}}, "ckpt.safetensors"); }),
              HasSubstr("'step' is not a non-negative integer"));
  EXPECT_EQ(b.step_count(), 2);  // failed restores change nothing
  const std::vector<TensorView> views = a.state_tensors(s);
  ASSERT_EQ(views.size(), 4u);
  EXPECT_EQ(views[0].name, "optim.m.layer.weight");
  EXPECT_EQ(views[3].name, "optim.v.layer.bias");
  EXPECT_EQ(views[3].data, a.v(s, 1));
}

// ---- clipping ----

TEST(OptimTest, ClipScalesToTheMaxNormExactly) {
  ParamStore s = make_store();
  s.zero_grad();
  const float g[9] = {3.f, 0.f, -4.f, 1.f, 2.f, 2.f, 0.f, 4.f, -2.f};  // norm sqrt(54)
  for (int j = 0; j < 6; ++j) s.grad(0)[j] = g[j];
  for (int j = 0; j < 3; ++j) s.grad(1)[j] = g[6 + j];
  EXPECT_NEAR(grad_norm(s), std::sqrt(54.0), 1e-12);
  EXPECT_NEAR(clip_grad_norm(s, 2.0), std::sqrt(54.0), 1e-12);
  EXPECT_NEAR(grad_norm(s), 2.0, 1e-6);
  const double scale = 2.0 / std::sqrt(54.0);  // the direction is kept
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(s.grad(0)[j], g[j] * scale, 1e-6);

  const std::vector<float> before = copy_of(s.grads(), s.buffer_numel());
  EXPECT_NEAR(clip_grad_norm(s, 5.0), 2.0, 1e-6);  // below the limit: untouched
  EXPECT_EQ(copy_of(s.grads(), s.buffer_numel()), before);
}

TEST(OptimTest, ClipLeavesNonFiniteGradientsAlone) {
  ParamStore s = make_store();
  s.zero_grad();
  s.grad(0)[0] = std::numeric_limits<float>::infinity();
  s.grad(1)[2] = 1.f;
  EXPECT_TRUE(std::isinf(clip_grad_norm(s, 1.0)));
  EXPECT_EQ(s.grad(1)[2], 1.f);
  s.grad(0)[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(std::isnan(clip_grad_norm(s, 1.0)));
  EXPECT_EQ(s.grad(1)[2], 1.f);
}

TEST(OptimTest, GradNormOfALargeStoreMatchesANaiveSum) {
  ParamStore s;
  s.add("big", {300, 1000}, Init::kZeros);
  s.add("small", {17}, Init::kZeros);
  s.allocate();
  Rng rng(11);
  double naive = 0.0;
  for (int i = 0; i < 2; ++i)
    for (int64_t j = 0; j < s.numel(i); ++j) {
      s.grad(i)[j] = rng.normal();
      naive += double{s.grad(i)[j]} * s.grad(i)[j];
    }
  const double norm = grad_norm(s);
  EXPECT_NEAR(norm, std::sqrt(naive), 1e-9 * norm);
  EXPECT_EQ(grad_norm(s), norm);  // deterministic
}

// ---- schedule ----

TEST(OptimTest, CosineScheduleValues) {
  const CosineSchedule c{.base_lr = 1e-3f, .min_lr = 1e-5f, .warmup_steps = 100,
                         .total_steps = 1100};
  EXPECT_EQ(cosine_lr(c, 0), 0.f);                       // warmup start
  EXPECT_FLOAT_EQ(cosine_lr(c, 50), 5e-4f);               // half way up
  EXPECT_FLOAT_EQ(cosine_lr(c, 99), 9.9e-4f);
  EXPECT_FLOAT_EQ(cosine_lr(c, 100), 1e-3f);              // warmup end: the peak
  EXPECT_FLOAT_EQ(cosine_lr(c, 600), (1e-3f + 1e-5f) / 2);  // cosine midpoint
  EXPECT_FLOAT_EQ(cosine_lr(c, 350), 1e-5f + 0.5f * (1e-3f - 1e-5f) * (1.f + std::sqrt(0.5f)));
  EXPECT_FLOAT_EQ(cosine_lr(c, 1100), 1e-5f);             // end
  EXPECT_FLOAT_EQ(cosine_lr(c, 5000), 1e-5f);             // and after it
  for (int64_t t = 100; t < 1100; ++t) ASSERT_GE(cosine_lr(c, t), cosine_lr(c, t + 1)) << t;

  const CosineSchedule no_warmup{.base_lr = 2e-4f, .min_lr = 0.f, .warmup_steps = 0,
                                 .total_steps = 10};
  EXPECT_FLOAT_EQ(cosine_lr(no_warmup, 0), 2e-4f);
  EXPECT_FLOAT_EQ(cosine_lr(no_warmup, 5), 1e-4f);
  EXPECT_NEAR(cosine_lr(no_warmup, 10), 0.f, 1e-12);
}

// ---- EMA ----

TEST(OptimTest, EmaMathSwapAndCopy) {
  ParamStore s = make_store();
  for (int64_t j = 0; j < s.buffer_numel(); ++j) s.values()[j] = 0.f;
  for (int i = 0; i < 2; ++i)
    for (int64_t j = 0; j < s.numel(i); ++j) s.value(i)[j] = 1.f;
  Ema ema(s, 0.9f);
  EXPECT_EQ(ema.value(s, 0)[0], 1.f);  // starts as a copy
  for (int i = 0; i < 2; ++i)
    for (int64_t j = 0; j < s.numel(i); ++j) s.value(i)[j] = 2.f;
  ema.update(s);
  EXPECT_FLOAT_EQ(ema.value(s, 0)[0], 1.1f);  // 0.9 * 1 + 0.1 * 2
  for (int i = 0; i < 2; ++i)
    for (int64_t j = 0; j < s.numel(i); ++j) s.value(i)[j] = 3.f;
  ema.update(s);
  EXPECT_FLOAT_EQ(ema.value(s, 1)[2], 1.29f);  // 0.9 * 1.1 + 0.1 * 3
  EXPECT_EQ(ema.update_count(), 2);

  ema.swap(s);
  EXPECT_FLOAT_EQ(s.value(0)[4], 1.29f);
  EXPECT_EQ(ema.value(s, 0)[4], 3.f);
  ema.swap(s);
  EXPECT_EQ(s.value(0)[4], 3.f);
  EXPECT_FLOAT_EQ(ema.value(s, 0)[4], 1.29f);
  ema.copy_to(s);
  EXPECT_FLOAT_EQ(s.value(1)[0], 1.29f);
  EXPECT_EQ(ema.state_tensors(s)[1].name, "ema.layer.bias");
}

// With warmup the decay starts at 0.1 and grows as (1 + n) / (10 + n) up to the given one: a
// run much shorter than 1 / (1 - decay) steps still ends with an average of its late weights.
TEST(OptimTest, EmaWarmupForgetsTheInitialWeights) {
  ParamStore s = make_store();
  for (int64_t j = 0; j < s.buffer_numel(); ++j) s.values()[j] = 0.f;
  Ema plain(s, 0.999f), warm(s, 0.999f, true);
  EXPECT_FLOAT_EQ(warm.decay_at(0), 0.1f);
  EXPECT_FLOAT_EQ(warm.decay_at(90), 0.91f);
  EXPECT_FLOAT_EQ(warm.decay_at(100000), 0.999f);
  EXPECT_FLOAT_EQ(plain.decay_at(0), 0.999f);
  for (int64_t j = 0; j < s.numel(0); ++j) s.value(0)[j] = 1.f;  // the weights move to 1
  for (int n = 0; n < 800; ++n) {
    plain.update(s);
    warm.update(s);
  }
  EXPECT_LT(plain.value(s, 0)[0], 0.6f);  // 1 - 0.999^800: still mostly the initial 0
  EXPECT_GT(warm.value(s, 0)[0], 0.999f);
}

// ---- training state ----

struct Trainer {
  ParamStore store = make_store();
  AdamW adam{store, {.lr = 0.05f, .weight_decay = 0.1f}};
  Ema ema{store, 0.8f};
  CosineSchedule schedule{.base_lr = 0.05f, .min_lr = 1e-3f, .warmup_steps = 3,
                          .total_steps = 10};

  void step() {
    quadratic_grad(store);
    clip_grad_norm(store, 0.5);
    adam.step(store, cosine_lr(schedule, adam.step_count()));
    ema.update(store);
  }
};

void expect_same_bits(const float* a, const float* b, int64_t n, const char* what) {
  EXPECT_EQ(std::memcmp(a, b, static_cast<size_t>(n) * sizeof(float)), 0) << what;
}

TEST(OptimTest, TrainingStateResumesBitForBit) {
  const auto dir = umf::test::scratch_dir();
  Rng rng(21);

  Trainer straight;
  straight.store.initialise(rng);
  Trainer first_half;
  std::memcpy(first_half.store.values(), straight.store.values(),
              static_cast<size_t>(straight.store.buffer_numel()) * sizeof(float));
  straight.ema = Ema(straight.store, 0.8f);
  first_half.ema = Ema(first_half.store, 0.8f);

  for (int t = 0; t < 10; ++t) straight.step();
  for (int t = 0; t < 5; ++t) first_half.step();
  save_training_state(dir / "state.safetensors", first_half.store, first_half.adam,
                      &first_half.ema, {{"epoch", "1"}});

  // fresh objects, deliberately different, then restored
  Trainer resumed;
  Rng other(99);
  resumed.store.initialise(other);
  resumed.adam.set_config({.lr = 1.f, .beta1 = 0.5f});
  resumed.ema = Ema(resumed.store, 0.1f);
  const auto metadata =
      load_training_state(dir / "state.safetensors", resumed.store, resumed.adam, &resumed.ema);
  EXPECT_EQ(metadata.at("epoch"), "1");
  EXPECT_EQ(resumed.adam.step_count(), 5);
  EXPECT_EQ(resumed.ema.decay(), 0.8f);
  EXPECT_EQ(resumed.ema.update_count(), 5);
  for (int t = 0; t < 5; ++t) resumed.step();

  const ParamStore& a = straight.store;
  const ParamStore& b = resumed.store;
  EXPECT_EQ(resumed.adam.step_count(), 10);
  expect_same_bits(a.values(), b.values(), a.buffer_numel(), "weights");
  for (int i = 0; i < a.size(); ++i) {
    expect_same_bits(straight.adam.m(a, i), resumed.adam.m(b, i), a.numel(i), "m");
    expect_same_bits(straight.adam.v(a, i), resumed.adam.v(b, i), a.numel(i), "v");
    expect_same_bits(straight.ema.value(a, i), resumed.ema.value(b, i), a.numel(i), "ema");
  }
}

TEST(OptimTest, TrainingStateFileContentsAndErrors) {
  const auto dir = umf::test::scratch_dir();
  const auto path = dir / "state.safetensors";
  Trainer t;
  t.step();
  save_training_state(path, t.store, t.adam, &t.ema);
  const SafetensorsFile file = safetensors_read(path);
  std::vector<std::string> names;
  for (const auto& e : file.tensors) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"ema.layer.bias", "ema.layer.weight", "layer.bias",
                                             "layer.weight", "optim.m.layer.bias",
                                             "optim.m.layer.weight", "optim.v.layer.bias",
                                             "optim.v.layer.weight"}));
  const auto optim_state = nlohmann::json::parse(file.metadata.at("optim"));
  EXPECT_EQ(optim_state.at("step"), 1);
  EXPECT_EQ(nlohmann::json::parse(file.metadata.at("ema")).at("updates"), 1);

  // resuming without an EMA ignores the EMA weights
  Trainer no_ema;
  load_training_state(path, no_ema.store, no_ema.adam, nullptr);
  EXPECT_EQ(no_ema.adam.step_count(), 1);

  // a model with one tensor more finds it missing; a model with one less finds it unexpected
  ParamStore bigger;
  bigger.add("layer.weight", {2, 3}, Init::kZeros);
  bigger.add("layer.bias", {3}, Init::kZeros);
  bigger.add("layer2.bias", {3}, Init::kZeros);
  bigger.allocate();
  AdamW bigger_adam(bigger);
  EXPECT_THAT(error_of([&] { load_training_state(path, bigger, bigger_adam, nullptr); }),
              AllOf(HasSubstr(path.string()), HasSubstr("tensor 'layer2.bias' not found")));
  ParamStore smaller;
  smaller.add("layer.weight", {2, 3}, Init::kZeros);
  smaller.allocate();
  AdamW smaller_adam(smaller);
  EXPECT_THAT(error_of([&] { load_training_state(path, smaller, smaller_adam, nullptr); }),
              AllOf(HasSubstr(path.string()), HasSubstr("unexpected tensor 'layer.bias'")));
  EXPECT_EQ(smaller_adam.step_count(), 0);

  // reserved metadata keys; a weights-only file has no optimiser state
  EXPECT_THAT(error_of([&] { save_training_state(path, t.store, t.adam, nullptr, {{"optim", "x"}}); }),
              HasSubstr("metadata key 'optim' is reserved"));
  save_from(t.store, dir / "weights.safetensors");
  EXPECT_THAT(error_of([&] { load_training_state(dir / "weights.safetensors", t.store, t.adam,
                                                 nullptr); }),
              AllOf(HasSubstr("weights.safetensors"), HasSubstr("metadata has no 'optim' state")));
}

}  // namespace
}  // namespace umf::nn
