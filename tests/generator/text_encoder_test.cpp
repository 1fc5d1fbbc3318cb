// Tests for text_encoder.cpp: gradients, padding, the empty-text null condition.
#include "umf/generator/text/text_encoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "gradcheck.h"
#include "test_paths.h"

namespace umf::text {
namespace {

TextEncoderConfig tiny_config() {
  TextEncoderConfig c;
  c.word_dim = 6;
  c.max_words = 5;
  c.layers = 2;
  c.dims = {8, 2, 12, 0.f};
  return c;
}

struct Fixture {
  nn::ParamStore store;
  TextEncoder encoder;
  std::vector<float> words;
  nn::Rng rng{11};
  static constexpr int B = 3, W = 4;
  int lengths[B] = {4, 2, 0};

  Fixture() {
    encoder = add_text_encoder(store, "text", tiny_config());
    store.allocate();
    store.initialise(rng);
    for (int64_t i = 0; i < store.buffer_numel(); ++i) store.values()[i] += 0.1f * rng.normal();
    words.resize(size_t(B) * W * 6);
    for (float& v : words) v = rng.normal();
  }
};

TEST(TextEncoderTest, GradientsMatchFiniteDifferences) {
  Fixture f;
  const int S = 1 + Fixture::W, C = 8;
  std::vector<float> w(size_t(Fixture::B) * S * C);
  for (float& v : w) v = f.rng.normal();
  TextEncoderActs acts;
  TextEncoderScratch scratch;
  auto loss = [&] {
    text_encoder_forward(acts, f.words.data(), f.lengths, f.store, f.encoder, Fixture::B,
                         Fixture::W, {});
    return test::weighted_sum(acts.out.data(), w.data(), w.size());
  };
  f.store.zero_grad();
  loss();
  text_encoder_backward(f.store, scratch, w.data(), acts, f.words.data(), f.encoder);
  for (int i = 0; i < f.store.size(); ++i) {
    const double error =
        test::grad_check_norm(f.store.value(i), f.store.grad(i), f.store.numel(i), loss);
    EXPECT_LE(error, 1e-3) << f.store.name(i);
  }
}

TEST(TextEncoderTest, PaddingWordsAreIgnored) {
  Fixture f;
  TextEncoderActs acts;
  text_encoder_forward(acts, f.words.data(), f.lengths, f.store, f.encoder, Fixture::B, Fixture::W,
                       {});
  const std::vector<float> before = acts.out;
  // sample 1 has 2 words: change words 2 and 3; sample 2 is empty: change everything
  for (int w = 2; w < Fixture::W; ++w)
    for (int d = 0; d < 6; ++d) f.words[(1 * Fixture::W + w) * 6 + d] += 3.f;
  for (int w = 0; w < Fixture::W; ++w)
    for (int d = 0; d < 6; ++d) f.words[(2 * Fixture::W + w) * 6 + d] -= 2.f;
  text_encoder_forward(acts, f.words.data(), f.lengths, f.store, f.encoder, Fixture::B, Fixture::W,
                       {});
  const int S = 1 + Fixture::W, C = 8;
  for (int b = 0; b < Fixture::B; ++b)
    for (int t = 0; t < 1 + f.lengths[b]; ++t)
      for (int c = 0; c < C; ++c) {
        const size_t i = (size_t(b) * S + t) * C + c;
        EXPECT_FLOAT_EQ(acts.out[i], before[i]) << b << " " << t;
      }
}

TEST(TextEncoderTest, EmptyTextIsOneLearnedNullCondition) {
  Fixture f;
  TextEncoderActs acts;
  int empty[Fixture::B] = {0, 0, 0};
  text_encoder_forward(acts, f.words.data(), empty, f.store, f.encoder, Fixture::B, Fixture::W, {});
  const int S = 1 + Fixture::W, C = 8;
  for (int b = 1; b < Fixture::B; ++b)
    for (int c = 0; c < C; ++c) EXPECT_FLOAT_EQ(acts.out[size_t(b) * S * C + c], acts.out[c]);
  // and with no word slots at all
  TextEncoderActs bare;
  text_encoder_forward(bare, nullptr, empty, f.store, f.encoder, Fixture::B, 0, {});
  for (int c = 0; c < C; ++c) EXPECT_NEAR(bare.out[c], acts.out[c], 1e-6);
}

TEST(TextEncoderTest, EmbedsTextsWithTheBundledVocabulary) {
  const Vocab vocab = Vocab::load(test::bundled_vocab_path());
  const WordBatch batch =
      embed_texts(vocab, {"A person walks forward.", "", "two people bow"}, 4);
  EXPECT_EQ(batch.B, 3);
  EXPECT_EQ(batch.D, 100);
  EXPECT_EQ(batch.lengths, (std::vector<int>{4, 0, 3}));  // "a person walks forward" cut at 4
  EXPECT_EQ(batch.W, 4);
  const float* walks = vocab.vector(*vocab.index("walks"));
  for (int d = 0; d < 100; ++d) EXPECT_EQ(batch.words[(0 * 4 + 2) * 100 + d], walks[d]);
  for (int d = 0; d < 100; ++d) EXPECT_EQ(batch.words[(2 * 4 + 3) * 100 + d], 0.f);  // padding
  // the encoder runs on it end to end
  TextEncoderConfig config;
  config.dims = {16, 2, 32, 0.f};
  config.max_words = 4;
  nn::ParamStore store;
  const TextEncoder encoder = add_text_encoder(store, "text", config);
  store.allocate();
  nn::Rng rng(3);
  store.initialise(rng);
  TextEncoderActs acts;
  text_encoder_forward(acts, batch.words.data(), batch.lengths.data(), store, encoder, batch.B,
                       batch.W, {});
  for (float v : acts.out) ASSERT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace umf::text
