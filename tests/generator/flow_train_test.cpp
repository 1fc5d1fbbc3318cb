// The flows' training losses: gradients (through the Context Adapter's every use in S-Flow)
// against finite differences, and a few optimiser steps lowering each loss on a fixed batch.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "flow_fixtures.h"
#include "gradcheck.h"
#include "umf/generator/flow/flow_train.h"
#include "umf/generator/nn/optim.h"

namespace umf::flow {
namespace {

constexpr int P = 16, R = 4, E = 8, B = 4, M = 3;

struct TinyModel : test::TinyFlowModel {
  explicit TinyModel(int adapter_layers = 2, bool shared_backbone = false,
                     bool context_input = false)
      : TinyFlowModel(true, R, E, adapter_layers, shared_backbone, context_input) {}
};

using test::randoms;

struct Batch {
  std::vector<float> z = randoms(size_t(B) * P * R, 1);
  std::vector<float> previous = randoms(size_t(B) * M * P * R, 2);
  std::vector<float> text = randoms(size_t(B) * E, 3);
  std::vector<int> dataset = {0, 1, 1, 0};
  std::vector<int> persons = {1, 3, 2, 1};
};

double prior_loss(TinyModel& m, Batch& b, uint64_t seed, std::vector<float>& dtext) {
  nn::Rng rng(seed);
  return prior_loss_and_grad(m.store, m.prior, m.schedule, b.z.data(), b.text.data(),
                             b.dataset.data(), B, rng, dtext, {});
}

double response_loss_with(TinyModel& m, Batch& b, uint64_t seed, std::vector<float>& dtext,
                          float start_noise, float time_exponent = 1.f) {
  nn::Rng rng(seed);
  return response_loss_and_grad(m.store, m.response, m.adapter, b.z.data(), b.previous.data(),
                                b.persons.data(), B, M, b.text.data(),
                                {0.5f, start_noise, time_exponent}, rng, dtext, {})
      .total;
}

double response_loss(TinyModel& m, Batch& b, uint64_t seed, std::vector<float>& dtext) {
  return response_loss_with(m, b, seed, dtext, 0.f);
}

// the reaction path from C + sigma eps_a (sflow_paths.h)
double noisy_start_response_loss(TinyModel& m, Batch& b, uint64_t seed, std::vector<float>& dtext) {
  return response_loss_with(m, b, seed, dtext, 0.7f);
}

// times u^3 (sflow_paths.h, sflow_time)
double early_times_response_loss(TinyModel& m, Batch& b, uint64_t seed, std::vector<float>& dtext) {
  return response_loss_with(m, b, seed, dtext, 0.f, 3.f);
}

void check_gradients(TinyModel& m, Batch& b,
                     double (*loss_fn)(TinyModel&, Batch&, uint64_t, std::vector<float>&),
                     const char* which) {
  std::vector<float> dtext, unused;
  m.store.zero_grad();
  loss_fn(m, b, 11, dtext);
  const std::vector<float> grads(m.store.grads(), m.store.grads() + m.store.buffer_numel());
  const auto loss = [&] { return loss_fn(m, b, 11, unused); };
  int checked = 0;
  for (int i = 0; i < m.store.size(); ++i) {
    const float* g = grads.data() + m.store.offset(i);
    double norm = 0;
    for (int64_t j = 0; j < m.store.numel(i); ++j) norm += std::abs(g[j]);
    if (norm == 0) continue;  // the other flow's tensors
    EXPECT_LE(test::grad_check_direction(m.store.value(i), g, m.store.numel(i), loss, i), 1.0)
        << which << ": " << m.store.name(i);
    ++checked;
  }
  EXPECT_GT(checked, 20) << which;
  EXPECT_LE(test::grad_check_direction(b.text.data(), dtext.data(), b.text.size(), loss, 77), 1.0)
      << which << ": pooled text";
}

// Both losses at once (the pooled text's gradient summed too).
double joint_loss(TinyModel& m, Batch& b, uint64_t seed, std::vector<float>& dtext) {
  std::vector<float> dtext_response;
  const double response = response_loss(m, b, seed, dtext_response);
  const double prior = prior_loss(m, b, seed + 1, dtext);
  for (size_t i = 0; i < dtext.size(); ++i) dtext[i] += dtext_response[i];
  return prior + response;
}

// 150 AdamW steps (lr 2e-3, clipped) on loss_fn, each with its own draws.
void adam_steps(TinyModel& m, Batch& b,
                double (*loss_fn)(TinyModel&, Batch&, uint64_t, std::vector<float>&)) {
  nn::AdamW adam(m.store);
  std::vector<float> dtext;
  for (int step = 0; step < 150; ++step) {
    m.store.zero_grad();
    loss_fn(m, b, 1000 + 2 * step, dtext);
    nn::clip_grad_norm(m.store, 1.0);
    adam.step(m.store, 2e-3f);
  }
  m.store.zero_grad();
}

// Trains both losses together; each falls below 0.7 of where it started.
void expect_both_losses_fall(TinyModel& m, Batch& b) {
  std::vector<float> dtext;
  const double prior_before = prior_loss(m, b, 99, dtext);
  const double response_before = response_loss(m, b, 99, dtext);
  adam_steps(m, b, joint_loss);
  const double prior_after = prior_loss(m, b, 99, dtext);
  const double response_after = response_loss(m, b, 99, dtext);
  EXPECT_LT(prior_after, 0.7 * prior_before);
  EXPECT_LT(response_after, 0.7 * response_before);
  std::printf("P-Flow loss %.3f -> %.3f, S-Flow %.3f -> %.3f\n", prior_before, prior_after,
              response_before, response_after);
}

TEST(FlowTrainTest, PriorGradientsMatchFiniteDifferences) {
  TinyModel m;
  Batch b;
  check_gradients(m, b, prior_loss, "P-Flow");
}

TEST(FlowTrainTest, ResponseGradientsReachTheContextAdapter) {
  TinyModel m;
  Batch b;
  check_gradients(m, b, response_loss, "S-Flow");
  // the adapter's tensors have gradients
  std::vector<float> dtext;
  m.store.zero_grad();
  response_loss(m, b, 11, dtext);
  double adapter_grad = 0;
  for (int i = 0; i < m.store.size(); ++i)
    if (m.store.name(i).rfind("sflow.context.", 0) == 0)
      for (int64_t j = 0; j < m.store.numel(i); ++j) adapter_grad += std::abs(m.store.grad(i)[j]);
  EXPECT_GT(adapter_grad, 0.0);
}

using LossFn = double (*)(TinyModel&, Batch&, uint64_t, std::vector<float>&);

// An S-Flow variant's loss: gradients against finite differences, a loss of its own (unless it
// is the plain one), and steps lowering it.
void expect_variant_trains(TinyModel& m, LossFn loss_fn, const char* which) {
  Batch b;
  check_gradients(m, b, loss_fn, which);
  std::vector<float> dtext;
  if (loss_fn != response_loss) {
    EXPECT_NE(loss_fn(m, b, 99, dtext), response_loss(m, b, 99, dtext)) << which;
  }
  const double before = loss_fn(m, b, 99, dtext);
  adam_steps(m, b, loss_fn);
  EXPECT_LT(loss_fn(m, b, 99, dtext), 0.7 * before) << which;
}

// The context reaches the loss through the noisy start too (dS/dC = I); the noise changes the
// loss, and steps still lower it.
TEST(FlowTrainTest, ResponseWithANoisyStartTrains) {
  TinyModel m;
  expect_variant_trains(m, noisy_start_response_loss, "S-Flow from a noisy start");
}

// Training times drawn as u^k (FlowConfig::response_time_exponent) move the loss, keep its
// gradients right, and steps still lower it.
TEST(FlowTrainTest, ResponseWithEarlyTimesTrains) {
  TinyModel m;
  expect_variant_trains(m, early_times_response_loss, "S-Flow at times u^3");
}

// With the context as S-Flow's third input half (FlowConfig::context_input) the Context Adapter
// gets that gradient too (finite differences through every use of C), and steps lower the loss.
TEST(FlowTrainTest, ResponseWithTheContextAsAnInputTrains) {
  TinyModel m(2, false, true);
  ASSERT_EQ(m.response.input_channels, 3 * R);
  expect_variant_trains(m, response_loss, "S-Flow with the context as an input");
}

// The shared-backbone ablation trains both losses at once: every backbone tensor's gradient is
// the sum of both flows' (checked against finite differences of the summed loss), S-Flow has no
// backbone of its own, and steps lower both losses.
TEST(FlowTrainTest, SharedBackboneGetsBothFlowsGradients) {
  TinyModel m(2, true);
  for (int i = 0; i < m.store.size(); ++i)
    EXPECT_NE(m.store.name(i).rfind("sflow.backbone.", 0), 0u) << m.store.name(i);
  EXPECT_EQ(m.response.backbone.norm.w, m.prior.backbone.norm.w);
  Batch b;
  check_gradients(m, b, joint_loss, "P-Flow + S-Flow on one backbone");
  expect_both_losses_fall(m, b);
}

// The no-adapter ablation: the context is the previous persons' mean latent, S-Flow's gradients
// still check and its loss still falls.
TEST(FlowTrainTest, ResponseWithoutAContextAdapterTrains) {
  TinyModel m(0);
  Batch b;
  check_gradients(m, b, response_loss, "S-Flow without the adapter");
  std::vector<float> dtext;
  const double before = response_loss(m, b, 99, dtext);
  adam_steps(m, b, response_loss);
  EXPECT_LT(response_loss(m, b, 99, dtext), 0.7 * before);
}

TEST(FlowTrainTest, StepsLowerBothLossesOnAFixedBatch) {
  TinyModel m;
  Batch b;
  expect_both_losses_fall(m, b);
}

}  // namespace
}  // namespace umf::flow
