// Multi-head attention (torch.nn.MultiheadAttention, batch-first), self or cross, with a key
// padding mask given as per-batch key lengths. No causal mask.
//
// Dimensions: B = batch, Tq = query tokens, Tk = key/value tokens, C = channels (embed_dim),
// H = heads, hd = C / H = head dim, L_b = kv_lengths[b] = valid keys of sample b.
//
//   q = query_in @ Wq^T + bq      Wq = in_proj_weight rows [0, C),   bq = in_proj_bias [0, C)
//   k = kv_in @ Wk^T + bk         Wk = in_proj_weight rows [C, 2C),  bk = in_proj_bias [C, 2C)
//   v = kv_in @ Wv^T + bv         Wv = in_proj_weight rows [2C, 3C), bv = in_proj_bias [2C, 3C)
//   per head h (columns [h*hd, (h+1)*hd) of q, k, v):
//     att = softmax(q_h k_h^T / sqrt(hd)) over keys j < L_b; att[.., j] = 0 exactly for j >= L_b
//     ctx_h = dropout(att) @ v_h
//   out = ctx @ out_proj_weight^T + out_proj_bias
//
// Padded QUERY rows (a query position beyond the sample's length) are computed like any other
// row: their outputs are well defined but meaningless, and the caller masks them in its losses
// (their gradients then arrive as zeros). Every sample needs at least one valid key (L_b >= 1).
// Attention dropout (PyTorch's MultiheadAttention(dropout=p) in training) is optional.
#pragma once

#include <cstddef>
#include <vector>

#include "umf/generator/nn/rng.h"

namespace umf::nn {

// What backward needs from forward. The caller owns one per attention layer (training) or one
// shared by all layers (inference); forward sizes it through reserve(), which only grows the
// buffers, so a cache already big enough is never reallocated.
// Size in floats: 2*B*Tq*C + 2*B*Tk*C + B*H*Tq*Tk, plus B*H*Tq*Tk with dropout.
struct AttentionCache {
  std::vector<float> q;     // (B, Tq, C) projected queries, head h in columns [h*hd, (h+1)*hd)
  std::vector<float> k;     // (B, Tk, C) projected keys
  std::vector<float> v;     // (B, Tk, C) projected values
  std::vector<float> att;   // (B, H, Tq, Tk) softmax probabilities (before dropout), 0 at masked keys
  std::vector<float> drop;  // (B, H, Tq, Tk) dropout scales (0 or 1/(1-p)); used iff has_dropout
  std::vector<float> ctx;   // (B, Tq, C) heads concatenated, the input of out_proj
  bool has_dropout = false;  // set by forward: whether drop was applied

  static size_t floats(int B, int Tq, int Tk, int C, int H, bool dropout);
  void reserve(int B, int Tq, int Tk, int C, int H, bool dropout);
};

// Backward's work buffers; one can be shared by every attention layer of a model.
// Size in floats: 2*B*Tq*C + 2*B*Tk*C + B*H*Tq*Tk.
struct AttentionScratch {
  std::vector<float> dq;    // (B, Tq, C) gradient w.r.t. q
  std::vector<float> dk;    // (B, Tk, C) gradient w.r.t. k
  std::vector<float> dv;    // (B, Tk, C) gradient w.r.t. v
  std::vector<float> dctx;  // (B, Tq, C) gradient w.r.t. ctx
  std::vector<float> datt;  // (B, H, Tq, Tk) gradient w.r.t. the scores (pre-softmax)

  static size_t floats(int B, int Tq, int Tk, int C, int H);
  void reserve(int B, int Tq, int Tk, int C, int H);
};

// out: (B, Tq, C), cache: sized here, query_in: (B, Tq, C), kv_in: (B, Tk, C) (the same pointer
// as query_in for self-attention), kv_lengths: (B) with 1 <= L_b <= Tk, or nullptr (all Tk keys),
// in_proj_w: (3C, C), in_proj_b: (3C) or nullptr, out_proj_w: (C, C), out_proj_b: (C) or nullptr.
// dropout_p in [0, 1) applies to att when rng != nullptr and dropout_p > 0 (training); the masks
// take one rng.next_u64() per call and do not depend on the thread count.
void attention_forward(float* out, AttentionCache& cache, const float* query_in,
                       const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                       const float* in_proj_b, const float* out_proj_w, const float* out_proj_b,
                       int B, int Tq, int Tk, int C, int H, float dropout_p = 0.f,
                       Rng* rng = nullptr);

// dquery_in: (B, Tq, C) or nullptr, dkv_in: (B, Tk, C) or nullptr (self-attention: the same
// buffer as dquery_in, both contributions are added), din_proj_w: (3C, C) or nullptr,
// din_proj_b: (3C) or nullptr, dout_proj_w: (C, C) or nullptr, dout_proj_b: (C) or nullptr,
// scratch: sized here, dout: (B, Tq, C), cache: from the forward with these inputs;
// other arguments as in forward.
void attention_backward(float* dquery_in, float* dkv_in, float* din_proj_w, float* din_proj_b,
                        float* dout_proj_w, float* dout_proj_b, AttentionScratch& scratch,
                        const float* dout, const AttentionCache& cache, const float* query_in,
                        const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                        const float* out_proj_w, int B, int Tq, int Tk, int C, int H);

// Naive references (loops, double accumulation, one thread), same contracts and the same cache
// contents (the same dropout masks for the same rng state).
void attention_forward_naive(float* out, AttentionCache& cache, const float* query_in,
                             const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                             const float* in_proj_b, const float* out_proj_w,
                             const float* out_proj_b, int B, int Tq, int Tk, int C, int H,
                             float dropout_p = 0.f, Rng* rng = nullptr);
void attention_backward_naive(float* dquery_in, float* dkv_in, float* din_proj_w,
                              float* din_proj_b, float* dout_proj_w, float* dout_proj_b,
                              AttentionScratch& scratch, const float* dout,
                              const AttentionCache& cache, const float* query_in,
                              const float* kv_in, const int* kv_lengths, const float* in_proj_w,
                              const float* out_proj_w, int B, int Tq, int Tk, int C, int H);

}  // namespace umf::nn
