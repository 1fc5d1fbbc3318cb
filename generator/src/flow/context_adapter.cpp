// S-Flow's Context Adapter, forward and backward (context_adapter.h).
#include "umf/generator/flow/context_adapter.h"

#include <algorithm>
#include <cassert>

#include "umf/generator/nn/ops.h"

namespace umf::flow {
namespace {

size_t rows(int B, int T) { return static_cast<size_t>(B) * T; }

// y = Linear_out(EncoderStack(Linear_in(z) + token_pos)): (B, N, R) from a.z.
void learned_summary(ContextAdapterActs& a, const nn::ParamStore& store, const ContextAdapter& net,
                     int B, int N, nn::RunMode mode, nn::FlopCounter* flops) {
  const int P = net.dims.latent_tokens, R = net.dims.latent_dim, C = net.dims.transformer.C;
  a.tokens.resize(rows(B, N) * C);
  nn::linear_apply(a.tokens.data(), a.z.data(), store, net.latent_in, B * N, flops);
  const float* pos = store.value(net.token_pos);
  for (size_t r = 0; r < rows(B, N); ++r) {  // the same (P, C) table for every person
    float* row = &a.tokens[r * C];
    const float* p = pos + (r % P) * C;
    for (int c = 0; c < C; ++c) row[c] += p[c];
  }
  nn::encoder_stack_forward(a.stack, a.tokens.data(), a.lengths.data(), store, net.stack, B, N,
                            mode, flops);
  a.y.resize(rows(B, N) * R);
  nn::linear_apply(a.y.data(), a.stack.out.data(), store, net.latent_out, B * N, flops);
}

}  // namespace

ContextAdapter add_context_adapter(nn::ParamStore& store, const std::string& prefix,
                                   const ContextAdapterDims& dims) {
  const int C = dims.transformer.C;
  ContextAdapter n;
  n.dims = dims;
  if (dims.layers == 0) return n;  // no adapter: nothing to learn
  n.latent_in = nn::add_linear(store, prefix + ".latent_in", dims.latent_dim, C);
  n.token_pos =
      store.add(prefix + ".token_pos", {dims.latent_tokens, C}, nn::Init::normal(0.02f), false);
  n.stack = nn::add_encoder_stack(store, prefix + ".stack", dims.transformer, dims.layers, true);
  n.latent_out = nn::add_linear(store, prefix + ".latent_out", C, dims.latent_dim);
  return n;
}

void context_adapter_forward(ContextAdapterActs& a, const float* z, const int* persons, int B,
                             int M, const nn::ParamStore& store, const ContextAdapter& net,
                             nn::RunMode mode, nn::FlopCounter* flops) {
  const int P = net.dims.latent_tokens, R = net.dims.latent_dim;
  const int N = M * P;
  a.B = B;
  a.M = M;
  a.persons.assign(persons, persons + B);
  a.lengths.resize(B);
  for (int b = 0; b < B; ++b) {
    assert(persons[b] >= 1 && persons[b] <= M);
    a.lengths[b] = persons[b] * P;
  }
  a.z.assign(z, z + rows(B, N) * R);
  if (net.dims.layers == 0) {
    a.y = a.z;
  } else {
    learned_summary(a, store, net, B, N, mode, flops);
  }
  a.context.assign(rows(B, P) * R, 0.f);
  for (int b = 0; b < B; ++b) {
    const float inv = 1.f / static_cast<float>(persons[b]);
    float* ctx = &a.context[rows(b, P) * R];
    for (int m = 0; m < persons[b]; ++m) {
      const float* y = &a.y[(rows(b, N) + rows(m, P)) * R];
      for (int i = 0; i < P * R; ++i) ctx[i] += inv * y[i];
    }
  }
}

void context_adapter_backward(nn::ParamStore& store, ContextAdapterScratch& s,
                              const float* dcontext, const ContextAdapterActs& a,
                              const ContextAdapter& net) {
  const int P = net.dims.latent_tokens, R = net.dims.latent_dim, C = net.dims.transformer.C;
  const int B = a.B, N = a.M * P;
  if (net.dims.layers == 0) return;  // no adapter: no parameters (the latents are constants)
  // context = mean over valid persons: padded persons' outputs get no gradient
  s.dy.assign(rows(B, N) * R, 0.f);
  for (int b = 0; b < B; ++b) {
    const float inv = 1.f / static_cast<float>(a.persons[b]);
    const float* dctx = dcontext + rows(b, P) * R;
    for (int m = 0; m < a.persons[b]; ++m) {
      float* dy = &s.dy[(rows(b, N) + rows(m, P)) * R];
      for (int i = 0; i < P * R; ++i) dy[i] = inv * dctx[i];
    }
  }
  s.dh.assign(rows(B, N) * C, 0.f);
  nn::linear_apply_backward(s.dh.data(), store, net.latent_out, s.dy.data(), a.stack.out.data(),
                            B * N);
  s.dtokens.assign(rows(B, N) * C, 0.f);
  nn::encoder_stack_backward(s.dtokens.data(), store, s.transformer, s.dh.data(), a.stack,
                             a.tokens.data(), a.lengths.data(), net.stack, B, N);
  float* dpos = store.grad(net.token_pos);
  for (size_t r = 0; r < rows(B, N); ++r) {
    const float* d = &s.dtokens[r * C];
    float* p = dpos + (r % P) * C;
    for (int c = 0; c < C; ++c) p[c] += d[c];
  }
  nn::linear_apply_backward(nullptr, store, net.latent_in, s.dtokens.data(), a.z.data(), B * N);
}

}  // namespace umf::flow
