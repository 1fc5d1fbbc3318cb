// S-Flow's Context Adapter: the persons generated so far, summarised as one latent-shaped context
// (../shared/docs/UMF-method.md, section 4).
//
// Dimensions: B = batch, M = person slots (padded), m_b = persons of sample b (1 <= m_b <= M),
// P = latent tokens per person, R = latent dims, C = the adapter's width, N = M * P tokens.
//
//   tokens = Linear_in(z) + token_pos[token index within its person]   (B, N, C)  z: (B, M, P, R)
//   h      = EncoderStack(tokens, key lengths m_b * P)                 (B, N, C)  final LN inside
//   y      = Linear_out(h)                                             (B, N, R)
//   C_b    = mean over the m_b persons of y[b, person]                 (B, P, R)
//
// Persons enter without an index of their own: the summary is the same for any order of them.
// With layers = 0 there is no adapter (the "no context adapter" ablation, a config's
// "adapter": null): no tensors, y = z, so C_b is the plain mean of the persons' latents.
// Parameter names under the prefix ("sflow.context."): latent_in, token_pos (P, C), stack.*,
// latent_out.
#pragma once

#include <string>
#include <vector>

#include "umf/generator/nn/params.h"
#include "umf/generator/nn/transformer.h"

namespace umf::flow {

struct ContextAdapterDims {
  nn::TransformerDims transformer{128, 4, 256, 0.1f};
  int layers = 2;          // 0: no adapter, C = the mean of the latents
  int latent_tokens = 16;  // P
  int latent_dim = 32;     // R
};

struct ContextAdapter {
  ContextAdapterDims dims;
  nn::LinearParams latent_in, latent_out;  // R -> C, C -> R
  int token_pos = -1;                      // (P, C)
  nn::EncoderStack stack;
};

ContextAdapter add_context_adapter(nn::ParamStore& store, const std::string& prefix,
                                   const ContextAdapterDims& dims);

struct ContextAdapterActs {
  int B = 0, M = 0;
  std::vector<int> persons;   // (B) m_b
  std::vector<int> lengths;   // (B) m_b * P
  std::vector<float> z;       // (B, N, R) the input, kept for the backward
  std::vector<float> tokens;  // (B, N, C)
  nn::EncoderStackActs stack;
  std::vector<float> y;       // (B, N, R)
  std::vector<float> context;  // (B, P, R)
};

struct ContextAdapterScratch {
  nn::TransformerScratch transformer;
  std::vector<float> dy, dh, dtokens;
};

// z: (B, M, P, R), persons: (B) the valid persons of each sample (slots beyond are ignored).
// The context in acts.context.
void context_adapter_forward(ContextAdapterActs& acts, const float* z, const int* persons, int B,
                             int M, const nn::ParamStore& store, const ContextAdapter& net,
                             nn::RunMode mode, nn::FlopCounter* flops = nullptr);

// dcontext: (B, P, R). Parameter gradients are added into the store (the latents are the frozen
// VAE's and get none).
void context_adapter_backward(nn::ParamStore& store, ContextAdapterScratch& scratch,
                              const float* dcontext, const ContextAdapterActs& acts,
                              const ContextAdapter& net);

}  // namespace umf::flow
