// Tests for transformer.cpp: finite-difference checks of whole encoder / decoder layers and
// SkipTransformers, padding behaviour, determinism, and a tiny model that overfits one batch.
#include "umf/generator/nn/transformer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gradcheck.h"
#include "umf/generator/nn/ops.h"
#include "umf/generator/nn/optim.h"

namespace umf::nn {
namespace {

using test::weighted_sum;

constexpr int B = 2, T = 5, Tm = 3;
const int kLengths[B] = {5, 3};
const int kMemoryLengths[B] = {3, 2};

TransformerDims tiny_dims(float dropout = 0.f) {
  TransformerDims d;
  d.C = 8;
  d.H = 2;
  d.FF = 12;
  d.dropout = dropout;
  return d;
}

std::vector<float> random_vector(size_t n, Rng& rng, float scale = 1.f) {
  std::vector<float> v(n);
  for (float& x : v) x = scale * rng.normal();
  return v;
}

// Perturbs every parameter of the store (so that LayerNorm weights are not all exactly 1 and
// biases not 0, which would hide gradient errors).
void randomise(ParamStore& store, Rng& rng) {
  store.initialise(rng);
  for (int64_t i = 0; i < store.buffer_numel(); ++i) store.values()[i] += 0.1f * rng.normal();
}

// Checks d(loss)/d(every parameter tensor) and d(loss)/d(each input) against finite differences.
// `loss` runs the forward and returns the weighted sum; `backward` fills the store's grads and the
// analytic input gradients from the same weights.
void expect_gradients_match(ParamStore& store, const std::function<double()>& loss,
                            const std::function<void()>& backward,
                            std::vector<std::pair<std::vector<float>*, std::vector<float>*>> inputs) {
  store.zero_grad();
  for (auto& [x, dx] : inputs) std::fill(dx->begin(), dx->end(), 0.f);
  backward();
  double worst = 0;
  for (int i = 0; i < store.size(); ++i) {
    const double error = test::grad_check_norm(store.value(i), store.grad(i), store.numel(i), loss);
    EXPECT_LE(error, 1e-3) << store.name(i);
    worst = std::max(worst, error);
  }
  int k = 0;
  for (auto& [x, dx] : inputs) {
    const double error = test::grad_check_norm(x->data(), dx->data(), x->size(), loss);
    EXPECT_LE(error, 1e-3) << "input " << k++;
    worst = std::max(worst, error);
  }
  ::testing::Test::RecordProperty("max_relative_error", std::to_string(worst));
}

TEST(TransformerTest, EncoderLayerGradientsMatchFiniteDifferences) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const EncoderLayer layer = add_encoder_layer(store, "enc", dims);
  store.allocate();
  Rng rng(1);
  randomise(store, rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng), dx(x.size());
  const std::vector<float> w = random_vector(x.size(), rng);
  EncoderLayerActs acts;
  TransformerScratch scratch;
  auto loss = [&] {
    encoder_layer_forward(acts, x.data(), kLengths, store, layer, B, T, dims, {});
    return weighted_sum(acts.output(), w.data(), w.size());
  };
  auto backward = [&] {
    loss();
    encoder_layer_backward(dx.data(), store, scratch, w.data(), acts, x.data(), kLengths, layer, B,
                           T, dims);
  };
  expect_gradients_match(store, loss, backward, {{&x, &dx}});
}

TEST(TransformerTest, DecoderLayerGradientsMatchFiniteDifferences) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const DecoderLayer layer = add_decoder_layer(store, "dec", dims);
  store.allocate();
  Rng rng(2);
  randomise(store, rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng), dx(x.size());
  std::vector<float> memory = random_vector(B * Tm * dims.C, rng), dmemory(memory.size());
  const std::vector<float> w = random_vector(x.size(), rng);
  DecoderLayerActs acts;
  TransformerScratch scratch;
  auto loss = [&] {
    decoder_layer_forward(acts, x.data(), kLengths, memory.data(), kMemoryLengths, store, layer, B,
                          T, Tm, dims, {});
    return weighted_sum(acts.output(), w.data(), w.size());
  };
  auto backward = [&] {
    loss();
    decoder_layer_backward(dx.data(), dmemory.data(), store, scratch, w.data(), acts, x.data(),
                           kLengths, memory.data(), kMemoryLengths, layer, B, T, Tm, dims);
  };
  expect_gradients_match(store, loss, backward, {{&x, &dx}, {&memory, &dmemory}});
}

TEST(TransformerTest, SkipEncoderGradientsMatchFiniteDifferences) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const SkipEncoder net = add_skip_encoder(store, "skip", dims, 5);
  store.allocate();
  Rng rng(3);
  randomise(store, rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng), dx(x.size());
  const std::vector<float> w = random_vector(x.size(), rng);
  SkipEncoderActs acts;
  TransformerScratch scratch;
  auto loss = [&] {
    skip_encoder_forward(acts, x.data(), kLengths, store, net, B, T, {});
    return weighted_sum(acts.out.data(), w.data(), w.size());
  };
  auto backward = [&] {
    loss();
    skip_encoder_backward(dx.data(), store, scratch, w.data(), acts, x.data(), kLengths, net, B, T);
  };
  expect_gradients_match(store, loss, backward, {{&x, &dx}});
}

TEST(TransformerTest, SkipDecoderGradientsMatchFiniteDifferences) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const SkipDecoder net = add_skip_decoder(store, "skip", dims, 3);
  store.allocate();
  Rng rng(4);
  randomise(store, rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng), dx(x.size());
  std::vector<float> memory = random_vector(B * Tm * dims.C, rng), dmemory(memory.size());
  const std::vector<float> w = random_vector(x.size(), rng);
  SkipDecoderActs acts;
  TransformerScratch scratch;
  auto loss = [&] {
    skip_decoder_forward(acts, x.data(), kLengths, memory.data(), kMemoryLengths, store, net, B, T,
                         Tm, {});
    return weighted_sum(acts.out.data(), w.data(), w.size());
  };
  auto backward = [&] {
    loss();
    skip_decoder_backward(dx.data(), dmemory.data(), store, scratch, w.data(), acts, x.data(),
                          kLengths, memory.data(), kMemoryLengths, net, B, T, Tm);
  };
  expect_gradients_match(store, loss, backward, {{&x, &dx}, {&memory, &dmemory}});
}

TEST(TransformerTest, EncoderStackGradientsMatchFiniteDifferences) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const EncoderStack stack = add_encoder_stack(store, "text", dims, 2, true);
  store.allocate();
  Rng rng(5);
  randomise(store, rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng), dx(x.size());
  const std::vector<float> w = random_vector(x.size(), rng);
  EncoderStackActs acts;
  TransformerScratch scratch;
  auto loss = [&] {
    encoder_stack_forward(acts, x.data(), kLengths, store, stack, B, T, {});
    return weighted_sum(acts.out.data(), w.data(), w.size());
  };
  auto backward = [&] {
    loss();
    encoder_stack_backward(dx.data(), store, scratch, w.data(), acts, x.data(), kLengths, stack, B,
                           T);
  };
  expect_gradients_match(store, loss, backward, {{&x, &dx}});
}

TEST(TransformerTest, ParameterNamesFollowPyTorch) {
  ParamStore store;
  add_skip_decoder(store, "vae.decoder", tiny_dims(), 3);
  for (const char* name :
       {"vae.decoder.input_blocks.0.self_attn.in_proj_weight",
        "vae.decoder.input_blocks.0.multihead_attn.out_proj.bias",
        "vae.decoder.middle_block.linear1.weight", "vae.decoder.output_blocks.0.norm3.bias",
        "vae.decoder.linear_blocks.0.weight", "vae.decoder.norm.weight"})
    EXPECT_GE(store.find(name), 0) << name;
  EXPECT_EQ(store.shape(store.find("vae.decoder.linear_blocks.0.weight")),
            (std::vector<int64_t>{8, 16}));
}

TEST(TransformerTest, PaddedTokensDoNotChangeValidOutputs) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const SkipEncoder net = add_skip_encoder(store, "skip", dims, 3);
  store.allocate();
  Rng rng(6);
  randomise(store, rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng);
  SkipEncoderActs acts;
  skip_encoder_forward(acts, x.data(), kLengths, store, net, B, T, {});
  const std::vector<float> before = acts.out;
  // sample 1 has 3 valid tokens: change its padding tokens 3 and 4
  for (int t = 3; t < T; ++t)
    for (int c = 0; c < dims.C; ++c) x[(1 * T + t) * dims.C + c] += 5.f;
  skip_encoder_forward(acts, x.data(), kLengths, store, net, B, T, {});
  for (int b = 0; b < B; ++b)
    for (int t = 0; t < kLengths[b]; ++t)
      for (int c = 0; c < dims.C; ++c) {
        const int i = (b * T + t) * dims.C + c;
        EXPECT_FLOAT_EQ(acts.out[i], before[i]) << b << " " << t;
      }
}

TEST(TransformerTest, SameSeedSameWeightsAndOutputs) {
  auto run = [](uint64_t seed, float dropout) {
    const TransformerDims dims = tiny_dims(dropout);
    ParamStore store;
    const SkipEncoder net = add_skip_encoder(store, "skip", dims, 3);
    store.allocate();
    Rng rng(seed);
    store.initialise(rng);
    std::vector<float> x = random_vector(B * T * dims.C, rng);
    SkipEncoderActs acts;
    Rng dropout_rng(seed + 100);
    skip_encoder_forward(acts, x.data(), kLengths, store, net, B, T, {true, &dropout_rng});
    return acts.out;
  };
  EXPECT_EQ(run(7, 0.1f), run(7, 0.1f));
  EXPECT_NE(run(7, 0.1f), run(8, 0.1f));
  EXPECT_NE(run(7, 0.1f), run(7, 0.f));  // dropout is on in training
}

TEST(TransformerTest, FlopsAreCounted) {
  const TransformerDims dims = tiny_dims();
  ParamStore store;
  const EncoderLayer layer = add_encoder_layer(store, "enc", dims);
  store.allocate();
  Rng rng(9);
  store.initialise(rng);
  std::vector<float> x = random_vector(B * T * dims.C, rng);
  EncoderLayerActs acts;
  FlopCounter flops;
  encoder_layer_forward(acts, x.data(), nullptr, store, layer, B, T, dims, {}, &flops);
  const double N = B * T, C = dims.C, FF = dims.FF;
  const double expected = 2 * N * 3 * C * C + 2 * 2 * B * T * T * C + 2 * N * C * C +  // attention
                          2 * 2 * N * C * FF;                                            // FFN
  EXPECT_DOUBLE_EQ(flops.flops, expected);
}

// A tiny model (Linear in, SkipTransformer, Linear out) fits one batch: the loss falls 100x.
TEST(TransformerTest, TinyModelOverfitsOneBatch) {
  TransformerDims dims = tiny_dims();
  dims.C = 16;
  dims.FF = 32;
  constexpr int F = 6;  // feature width
  ParamStore store;
  const LinearParams in = add_linear(store, "in", F, dims.C);
  const SkipEncoder net = add_skip_encoder(store, "net", dims, 3);
  const LinearParams out = add_linear(store, "out", dims.C, F);
  store.allocate();
  Rng rng(10);
  store.initialise(rng);
  const int N = B * T;
  const std::vector<float> x = random_vector(N * F, rng), target = random_vector(N * F, rng);
  std::vector<float> row_weight(N, 0.f);
  for (int b = 0; b < B; ++b)
    for (int t = 0; t < kLengths[b]; ++t) row_weight[b * T + t] = 1.f;
  std::vector<float> h(N * dims.C), y(N * F), dy(N * F), dh(N * dims.C);
  SkipEncoderActs acts;
  TransformerScratch scratch;
  AdamWConfig config;
  config.lr = 3e-3f;
  AdamW optim(store, config);
  float first = 0, last = 0;
  for (int step = 0; step < 400; ++step) {
    linear_apply(h.data(), x.data(), store, in, N);
    skip_encoder_forward(acts, h.data(), kLengths, store, net, B, T, {});
    linear_apply(y.data(), acts.out.data(), store, out, N);
    const float loss = mse_forward(y.data(), target.data(), row_weight.data(), N, F);
    if (step == 0) first = loss;
    last = loss;
    store.zero_grad();
    std::fill(dy.begin(), dy.end(), 0.f);
    mse_backward(dy.data(), nullptr, y.data(), target.data(), row_weight.data(), N, F);
    std::vector<float> dnet(N * dims.C, 0.f);
    linear_apply_backward(dnet.data(), store, out, dy.data(), acts.out.data(), N);
    std::fill(dh.begin(), dh.end(), 0.f);
    skip_encoder_backward(dh.data(), store, scratch, dnet.data(), acts, h.data(), kLengths, net, B,
                          T);
    linear_apply_backward(nullptr, store, in, dh.data(), x.data(), N);
    clip_grad_norm(store, 1.0);
    optim.step(store);
  }
  EXPECT_LT(last, first / 100.f) << "first " << first << ", last " << last;
}

}  // namespace
}  // namespace umf::nn
