// The text encoder (see text_encoder.h).
#include "umf/generator/text/text_encoder.h"

#include <algorithm>
#include <cassert>

#include "umf/generator/nn/ops.h"

namespace umf::text {

WordBatch embed_texts(const Vocab& vocab, const std::vector<std::string>& texts, int max_words) {
  WordBatch batch;
  batch.B = static_cast<int>(texts.size());
  batch.D = vocab.dim();
  std::vector<TextEncoding> encodings;
  for (const std::string& text : texts) {
    encodings.push_back(vocab.encode(text));
    const int n = std::min(static_cast<int>(encodings.back().ids.size()), max_words);
    batch.lengths.push_back(n);
    batch.W = std::max(batch.W, n);
  }
  batch.words.assign(size_t(batch.B) * batch.W * batch.D, 0.f);
  for (int b = 0; b < batch.B; ++b)
    for (int w = 0; w < batch.lengths[b]; ++w) {
      const float* v = vocab.vector(encodings[b].ids[w]);
      std::copy(v, v + batch.D, &batch.words[(size_t(b) * batch.W + w) * batch.D]);
    }
  return batch;
}

TextEncoder add_text_encoder(nn::ParamStore& store, const std::string& prefix,
                             const TextEncoderConfig& config) {
  TextEncoder e;
  e.config = config;
  const int C = config.dims.C;
  e.proj = nn::add_linear(store, prefix + ".proj", config.word_dim, C);
  e.summary = store.add(prefix + ".summary_token", {C}, nn::Init::normal(0.02f), false);
  e.pos = store.add(prefix + ".pos", {1 + config.max_words, C}, nn::Init::normal(0.02f), false);
  e.head = nn::add_encoder_stack(store, prefix + ".head", config.dims, config.layers, false);
  e.norm = nn::add_layernorm(store, prefix + ".norm", C);
  return e;
}

void text_encoder_forward(TextEncoderActs& acts, const float* words, const int* lengths,
                          const nn::ParamStore& store, const TextEncoder& encoder, int B, int W,
                          nn::RunMode mode, nn::FlopCounter* flops) {
  assert(W <= encoder.config.max_words);
  const int C = encoder.config.dims.C;
  const int S = 1 + W;
  acts.B = B;
  acts.W = W;
  acts.projected.resize(size_t(B) * W * C);
  acts.tokens.resize(size_t(B) * S * C);
  acts.key_lengths.resize(B);
  // tokens[b, 1+w] = Linear(words[b, w]); tokens[b, 0] = summary
  if (W > 0) nn::linear_apply(acts.projected.data(), words, store, encoder.proj, B * W, flops);
  const float* summary = store.value(encoder.summary);
  for (int b = 0; b < B; ++b) {
    assert(lengths[b] >= 0 && lengths[b] <= W);
    acts.key_lengths[b] = 1 + lengths[b];
    float* row = &acts.tokens[size_t(b) * S * C];
    std::copy(summary, summary + C, row);
    std::copy(&acts.projected[size_t(b) * W * C], &acts.projected[size_t(b + 1) * W * C], row + C);
  }
  // x = tokens + pos
  nn::pos_embedding_forward(acts.tokens.data(), acts.tokens.data(), store.value(encoder.pos), B, S,
                            C);
  nn::encoder_stack_forward(acts.head, acts.tokens.data(), acts.key_lengths.data(), store,
                            encoder.head, B, S, mode, flops);
  // out = LN(head)
  acts.out.resize(size_t(B) * S * C);
  acts.mean.resize(size_t(B) * S);
  acts.rstd.resize(size_t(B) * S);
  nn::layernorm_forward(acts.out.data(), acts.mean.data(), acts.rstd.data(), acts.head.out.data(),
                        store.value(encoder.norm.w), store.value(encoder.norm.b), B * S, C);
}

void text_encoder_backward(nn::ParamStore& store, TextEncoderScratch& s, const float* dout,
                           const TextEncoderActs& acts, const float* words,
                           const TextEncoder& encoder) {
  const int B = acts.B, W = acts.W, S = 1 + W, C = encoder.config.dims.C;
  const size_t n = size_t(B) * S * C;
  // out = LN(head)
  s.dhead_out.assign(n, 0.f);
  nn::layernorm_backward(s.dhead_out.data(), store.grad(encoder.norm.w), store.grad(encoder.norm.b),
                         dout, acts.head.out.data(), store.value(encoder.norm.w), acts.mean.data(),
                         acts.rstd.data(), B * S, C);
  s.dtokens.assign(n, 0.f);
  nn::encoder_stack_backward(s.dtokens.data(), store, s.transformer, s.dhead_out.data(), acts.head,
                             acts.tokens.data(), acts.key_lengths.data(), encoder.head, B, S);
  // x = tokens + pos (dtokens passes through unchanged)
  nn::pos_embedding_backward(nullptr, store.grad(encoder.pos), s.dtokens.data(), B, S, C);
  // tokens[b, 0] = summary; tokens[b, 1+w] = Linear(words[b, w])
  float* dsummary = store.grad(encoder.summary);
  s.dprojected.resize(size_t(B) * W * C);
  for (int b = 0; b < B; ++b) {
    const float* row = &s.dtokens[size_t(b) * S * C];
    for (int c = 0; c < C; ++c) dsummary[c] += row[c];
    std::copy(row + C, row + size_t(S) * C, &s.dprojected[size_t(b) * W * C]);
  }
  if (W > 0)
    nn::linear_apply_backward(nullptr, store, encoder.proj, s.dprojected.data(), words, B * W);
}

}  // namespace umf::text
