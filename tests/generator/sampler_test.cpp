// "1 + N" sampling with random weights: the step split, N = 1 uses no S-Flow, the number of
// network passes, determinism for a seed, guidance at w = 1 ignoring the null text, and each
// flow's own guidance scale.
#include <gtest/gtest.h>

#include <cmath>

#include "flow_fixtures.h"
#include "umf/generator/flow/sampler.h"

namespace umf::flow {
namespace {

constexpr int P = 16, R = 4, E = 8;

struct TinyModel : test::TinyFlowModel {
  FlowNets nets;
  explicit TinyModel(bool context_input = false)
      : TinyFlowModel(false, R, E, 2, false, context_input) {
    nets = {&store, &store, &prior, &response, &adapter, schedule};
  }
};

TextCondition texts(uint64_t seed) {
  nn::Rng rng(seed);
  TextCondition t;
  for (auto* v : {&t.prior, &t.prior_null, &t.response, &t.response_null}) {
    v->resize(E);
    for (float& x : *v) x = rng.normal();
  }
  return t;
}

// 4 P-Flow steps (two stages), 2 S-Flow steps: enough to tell samples apart.
SamplerBudget short_budget() {
  SamplerBudget budget;
  budget.prior_steps = 4;
  budget.response_steps = 2;
  return budget;
}

TEST(SamplerTest, StageStepsFavourTheLowResolution) {
  EXPECT_EQ(stage_steps(50, 2, 2.0), (std::vector<int>{33, 17}));
  EXPECT_EQ(stage_steps(50, 1, 2.0), (std::vector<int>{50}));
  const std::vector<int> three = stage_steps(10, 3, 2.0);
  EXPECT_EQ(three[0] + three[1] + three[2], 10);
  EXPECT_GE(three[0], three[1]);
  EXPECT_GE(three[1], three[2]);
  EXPECT_EQ(stage_steps(2, 2, 2.0), (std::vector<int>{1, 1}));
  // another ratio: 4:1, 1:1 (an even split) and 16:4:1
  EXPECT_EQ(stage_steps(50, 2, 4.0), (std::vector<int>{40, 10}));
  EXPECT_EQ(stage_steps(50, 2, 1.0), (std::vector<int>{25, 25}));
  EXPECT_EQ(stage_steps(21, 3, 4.0), (std::vector<int>{16, 4, 1}));
}

TEST(SamplerTest, OnePersonUsesNoSFlowAndEachFurtherPersonOnePass) {
  TinyModel m;
  const TextCondition text = texts(1);
  SamplerBudget budget;
  budget.prior_steps = 6;
  budget.response_steps = 3;
  SamplerCounts one;
  nn::Rng rng(5);
  const auto single = sample_people(m.nets, text, 1, budget, rng, &one);
  ASSERT_EQ(single.size(), 1u);
  EXPECT_EQ(single[0].size(), size_t(P) * R);
  EXPECT_EQ(one.prior_evaluations, 6);  // Euler: one per step
  EXPECT_EQ(one.response_evaluations, 0);
  EXPECT_EQ(one.adapter_evaluations, 0);

  SamplerCounts four;
  budget.solver = Solver::kRk4;
  const auto group = sample_people(m.nets, text, 4, budget, rng, &four);
  ASSERT_EQ(group.size(), 4u);
  EXPECT_EQ(four.prior_evaluations, 4 * 6);  // RK4: four per step
  EXPECT_EQ(four.response_evaluations, 3 * 4 * 3);
  EXPECT_EQ(four.adapter_evaluations, 3);
  for (const auto& z : group)
    for (float v : z) ASSERT_TRUE(std::isfinite(v));
  EXPECT_NE(group[1], group[2]);
}

TEST(SamplerTest, DeterministicForASeed) {
  TinyModel m;
  const TextCondition text = texts(2);
  SamplerBudget budget = short_budget();
  nn::Rng a(9), b(9), c(10);
  const auto first = sample_people(m.nets, text, 3, budget, a);
  EXPECT_EQ(sample_people(m.nets, text, 3, budget, b), first);
  EXPECT_NE(sample_people(m.nets, text, 3, budget, c), first);
}

TEST(SamplerTest, GuidanceOfOneIsTheConditionalVelocity) {
  TinyModel m;
  SamplerBudget budget = short_budget();
  budget.cfg = 1.f;
  budget.response_cfg = 1.f;
  const TextCondition text = texts(3);
  TextCondition other_null = text;
  other_null.prior_null = texts(4).prior_null;
  other_null.response_null = texts(4).response_null;
  nn::Rng a(1), b(1);
  EXPECT_EQ(sample_people(m.nets, text, 2, budget, a),
            sample_people(m.nets, other_null, 2, budget, b));
  budget.cfg = 3.f;
  budget.response_cfg = 3.f;
  nn::Rng c(1), d(1);
  EXPECT_NE(sample_people(m.nets, text, 2, budget, c),
            sample_people(m.nets, other_null, 2, budget, d));
}

// S-Flow's reaction path from C + sigma eps_a: the first person as without it, the others
// otherwise, the same for a seed.
TEST(SamplerTest, ANoisyResponseStartChangesOnlyTheResponses) {
  TinyModel m;
  SamplerBudget budget = short_budget();
  const TextCondition text = texts(5);
  const auto people = [&](float noise) {
    FlowNets nets = m.nets;
    nets.response_start_noise = noise;
    nn::Rng rng(3);
    return sample_people(nets, text, 3, budget, rng);
  };
  const auto plain = people(0.f), noisy = people(1.f);
  EXPECT_EQ(noisy[0], plain[0]);
  EXPECT_NE(noisy[1], plain[1]);
  EXPECT_NE(noisy[2], plain[2]);
  EXPECT_EQ(people(1.f), noisy);
}

// An S-Flow that takes the context as an input samples with it: with the context's input
// weights zero it is the same network as one without (every other weight copied), and its
// responders are the same; with them not zero, they differ.
TEST(SamplerTest, TheContextAsAnInputReachesTheResponses) {
  TinyModel plain, with(true);
  for (int i = 0; i < with.store.size(); ++i) {
    const int j = plain.store.find(with.store.name(i));
    ASSERT_GE(j, 0) << with.store.name(i);
    if (with.store.name(i) != "sflow.latent_in.weight") {
      std::copy_n(plain.store.value(j), plain.store.numel(j), with.store.value(i));
      continue;
    }
    for (int o = 0; o < with.store.shape(i)[0]; ++o)  // (C, 3R) from (C, 2R), zeros for C's
      for (int k = 0; k < 3 * R; ++k)
        with.store.value(i)[o * 3 * R + k] = k < 2 * R ? plain.store.value(j)[o * 2 * R + k] : 0.f;
  }
  const SamplerBudget budget = short_budget();
  const TextCondition text = texts(5);
  const auto people = [&](const FlowNets& nets) {
    nn::Rng rng(3);
    return sample_people(nets, text, 3, budget, rng);
  };
  const auto base = people(plain.nets);
  const auto same = people(with.nets);
  ASSERT_EQ(same.size(), 3u);
  for (int p = 0; p < 3; ++p)
    for (size_t i = 0; i < base[p].size(); ++i) ASSERT_NEAR(same[p][i], base[p][i], 1e-5f) << p;
  const int w = with.store.find("sflow.latent_in.weight");
  for (int o = 0; o < with.store.shape(w)[0]; ++o) with.store.value(w)[o * 3 * R + 2 * R] = 0.5f;
  const auto other = people(with.nets);
  EXPECT_EQ(other[0], base[0]);  // P-Flow's person
  EXPECT_NE(other[1], same[1]);
}

// P-Flow's scale guides the first person only, S-Flow's every further one: at w = 1 a flow's
// null text makes no difference, at w = 3 it does.
TEST(SamplerTest, EachFlowHasItsOwnGuidanceScale) {
  TinyModel m;
  SamplerBudget budget = short_budget();
  const TextCondition text = texts(3);
  TextCondition other_prior_null = text, other_response_null = text;
  other_prior_null.prior_null = texts(4).prior_null;
  other_response_null.response_null = texts(4).response_null;
  const auto people = [&](const TextCondition& t) {
    nn::Rng rng(1);
    return sample_people(m.nets, t, 2, budget, rng);
  };
  budget.cfg = 3.f;
  budget.response_cfg = 1.f;
  const auto guided_prior = people(text);
  EXPECT_EQ(people(other_response_null), guided_prior);
  const auto other_prior = people(other_prior_null);
  EXPECT_NE(other_prior[0], guided_prior[0]);
  EXPECT_NE(other_prior[1], guided_prior[1]);  // the response follows its context
  budget.cfg = 1.f;
  budget.response_cfg = 3.f;
  const auto guided_response = people(text);
  EXPECT_EQ(people(other_prior_null), guided_response);
  const auto other_response = people(other_response_null);
  EXPECT_EQ(other_response[0], guided_response[0]);
  EXPECT_NE(other_response[1], guided_response[1]);
}

}  // namespace
}  // namespace umf::flow
