// The text encoder: frozen word vectors -> Linear -> [summary token; words] + positional
// embedding -> trainable transformer head -> LayerNorm.
//
// UMF uses frozen CLIP ViT-L/14 with a trainable 2-layer transformer head pooled at the
// end-of-text token. CLIP cannot be had here, so frozen 100-d word vectors (vocab.h) take its
// place, and a learned summary token, prepended to the words, is the pooled output.
//
// Dimensions: B = batch, W = words per text (padded), D = word-vector dims, C = width,
// S = 1 + W tokens (the summary token first).
//
//   tokens[b, 0]   = summary                                   (learned, (C))
//   tokens[b, 1+w] = Linear(words[b, w])                       (D -> C)
//   x   = tokens + pos[0..S)                                   (learned, (1 + max_words, C))
//   out = LN(EncoderStack(x, key lengths 1 + len_b))           (head: `layers` post-norm layers)
//   pooled[b] = out[b, 0]; word tokens = out[b, 1..]
// An empty text (len_b = 0) sees only its summary token: its output is the learned null
// condition of classifier-free guidance.
//
// Parameter names: "<prefix>.proj.weight/bias", "<prefix>.summary_token", "<prefix>.pos",
// "<prefix>.head.layers.<i>.*", "<prefix>.norm.weight/bias".
#pragma once

#include <string>
#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/transformer.h"
#include "umf/generator/text/vocab.h"

namespace umf::text {

struct TextEncoderConfig {
  int word_dim = 100;  // D: dims of the frozen word vectors
  int max_words = 32;  // longest text in words; longer texts are cut by the caller
  int layers = 2;      // transformer head depth
  nn::TransformerDims dims{256, 4, 1024, 0.1f};
};

struct TextEncoder {
  TextEncoderConfig config;
  nn::LinearParams proj;  // D -> C
  int summary = -1;       // (C)
  int pos = -1;           // (1 + max_words, C)
  nn::EncoderStack head;  // no final norm of its own
  nn::LayerNormParams norm;
};

struct TextEncoderActs {
  std::vector<float> projected;  // (B, W, C) Linear(words)
  std::vector<float> tokens;     // (B, S, C) summary + words + pos: the head's input
  std::vector<int> key_lengths;  // (B) 1 + len_b
  nn::EncoderStackActs head;
  std::vector<float> mean, rstd;  // (B*S)
  std::vector<float> out;         // (B, S, C)
  int B = 0, W = 0;
};

struct TextEncoderScratch {
  nn::TransformerScratch transformer;
  std::vector<float> dhead_out, dtokens, dprojected;  // (B, S, C), (B, S, C), (B, W, C)
};

// A batch of texts as the encoder's input: the frozen vectors of their words.
struct WordBatch {
  int B = 0;                  // texts
  int W = 0;                  // words per text (the longest, at most max_words)
  int D = 0;                  // word-vector dims
  std::vector<float> words;   // (B, W, D); rows beyond a text's length are zeros
  std::vector<int> lengths;   // (B) words of each text, cut at max_words; "" gives 0
};

// Tokenizes and looks up every text (unknown words take the vocabulary's unknown vector); texts
// longer than max_words keep their first max_words words.
WordBatch embed_texts(const Vocab& vocab, const std::vector<std::string>& texts, int max_words);

TextEncoder add_text_encoder(nn::ParamStore& store, const std::string& prefix,
                             const TextEncoderConfig& config);

// words: (B, W, D) frozen vectors (rows beyond lengths[b] are ignored), lengths: (B) in [0, W],
// W <= max_words. Output in acts.out (B, 1 + W, C); pooled vector of sample b: acts.out row b*S.
void text_encoder_forward(TextEncoderActs& acts, const float* words, const int* lengths,
                          const nn::ParamStore& store, const TextEncoder& encoder, int B, int W,
                          nn::RunMode mode, nn::FlopCounter* flops = nullptr);

// dout: (B, 1 + W, C) gradient of acts.out (pooled and word tokens); grads added into the store.
// The word vectors are frozen: no gradient flows to them.
void text_encoder_backward(nn::ParamStore& store, TextEncoderScratch& scratch, const float* dout,
                           const TextEncoderActs& acts, const float* words,
                           const TextEncoder& encoder);

}  // namespace umf::text
